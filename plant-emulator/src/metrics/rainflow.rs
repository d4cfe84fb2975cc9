//! Rainflow cycle counting per ASTM E1049-85 (reapproved 2017), §5.4.4, and
//! damage-equivalent loads (DEL) from the counted cycles.
//!
//! # Why hand-written
//!
//! No maintained Rust crate implements ASTM E1049 rainflow counting (crates.io has only
//! unmaintained or undocumented attempts without a test against the standard's example), and
//! the algorithm is twenty lines. It is checked against the standard's own worked example
//! (E1049 Fig. 6 / Table 4) in `tests/metrics_rainflow.rs`.
//!
//! # Algorithm (§5.4.4, "rainflow counting")
//!
//! The signal is first reduced to its turning points (peaks and valleys; plateaus collapse to
//! one point; the first and last samples count as turning points). Then, with `X` the range
//! between the two most recent points and `Y` the range before it:
//! 1. read the next turning point (at the end, go to 6);
//! 2. with fewer than three points, go to 1;
//! 3. if `X < Y`, go to 1;
//! 4. if `Y` contains the starting point, go to 5; otherwise count `Y` as one cycle, discard
//!    both its points and go to 2;
//! 5. count `Y` as a half cycle, discard its first point (the starting point moves on), go to 2;
//! 6. count every remaining range as a half cycle.
//!
//! # Damage-equivalent load
//!
//! `DEL_m = (Σ nᵢ Sᵢ^m / N_eq)^(1/m)`, the constant-range load that does the same Palmgren-Miner
//! damage in `N_eq` cycles as the counted spectrum for a Wöhler (S-N) slope `m`. As NREL's
//! pCrunch reports it, `N_eq` is the window length in seconds times a 1 Hz equivalent
//! frequency; ranges are used unbinned and without a Goodman mean correction.

/// One counted cycle (or half cycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    /// Range (peak to valley), in the signal's unit.
    pub range: f64,
    /// Mean of the two turning points, in the signal's unit.
    pub mean: f64,
    /// 1.0 for a full cycle, 0.5 for a half cycle.
    pub count: f64,
}

/// The turning points (alternating peaks and valleys) of `x`, first and last sample included.
///
/// Non-finite samples are skipped, so a `NaN` cannot poison the count.
pub fn turning_points(x: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &v in x.iter().filter(|v| v.is_finite()) {
        match out.len() {
            0 => out.push(v),
            1 => {
                // Exact equality is intended: a repeated sample is not a reversal.
                #[allow(clippy::float_cmp)]
                if v != out[0] {
                    out.push(v);
                }
            }
            n => {
                let a = out[n - 2];
                let b = out[n - 1];
                #[allow(clippy::float_cmp)]
                if v == b {
                    continue;
                }
                // Still moving in the same direction: the last point was not a reversal.
                if (b - a) * (v - b) > 0.0 {
                    out[n - 1] = v;
                } else {
                    out.push(v);
                }
            }
        }
    }
    out
}

/// Rainflow-count the signal `x` (raw samples; turning points are extracted first).
pub fn count(x: &[f64]) -> Vec<Cycle> {
    count_reversals(&turning_points(x))
}

/// Rainflow-count a sequence that already consists of turning points (ASTM §5.4.4).
pub fn count_reversals(reversals: &[f64]) -> Vec<Cycle> {
    let mut cycles = Vec::new();
    let mut stack: Vec<f64> = Vec::with_capacity(64);
    let cycle = |a: f64, b: f64, count: f64| Cycle {
        range: (a - b).abs(),
        mean: 0.5 * (a + b),
        count,
    };
    for &p in reversals {
        stack.push(p);
        while stack.len() >= 3 {
            let n = stack.len();
            let x = (stack[n - 1] - stack[n - 2]).abs();
            let y = (stack[n - 2] - stack[n - 3]).abs();
            if x < y {
                break;
            }
            if n == 3 {
                // Y contains the starting point: half cycle, the start moves on.
                cycles.push(cycle(stack[0], stack[1], 0.5));
                stack.remove(0);
            } else {
                cycles.push(cycle(stack[n - 3], stack[n - 2], 1.0));
                let last = stack[n - 1];
                stack.truncate(n - 3);
                stack.push(last);
            }
        }
    }
    for w in stack.windows(2) {
        cycles.push(cycle(w[0], w[1], 0.5));
    }
    cycles
}

/// Damage-equivalent load for Wöhler slope `m` over `equivalent_cycles` cycles
/// (see the module docs). Returns 0 for no cycles or a non-positive cycle count.
pub fn damage_equivalent_load(cycles: &[Cycle], m: f64, equivalent_cycles: f64) -> f64 {
    if cycles.is_empty() || equivalent_cycles <= 0.0 {
        return 0.0;
    }
    let damage: f64 = cycles.iter().map(|c| c.count * c.range.powf(m)).sum();
    (damage / equivalent_cycles).powf(1.0 / m)
}
