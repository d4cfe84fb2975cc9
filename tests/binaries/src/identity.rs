//! The bit-identity check of a run over a bus against the in-process run of the same scenario:
//! `cargo xtask fil` (the image over `slcan:`) and the `slcand_fil` HIL test (the image over
//! SocketCAN through `slcand`) both use it.
//!
//! A firmware image also sends heartbeats, which the in-process run has not, so the run's
//! frame totals are left out of the comparison, except its reference counts. Of the run's
//! `bus` figures (interface, wall time, round trips and bus load differ with the transport by
//! design) only the transport-independent counts are compared ([`BUS_COUNTS`]).

use serde_json::Value;

/// The counts of a run's `bus` figures that are the same over every transport: periods run,
/// references accepted, missing and stale, frames rejected.
pub const BUS_COUNTS: [&str; 5] = [
    "periods",
    "references_accepted",
    "references_missing",
    "references_stale",
    "frames_rejected",
];

/// Ok when the scenario and the first run of two `metrics.json` documents agree exactly (every
/// number bit for bit), except the run's `frames` totals other than `references_accepted` and
/// `references_missing` and its `bus` figures other than [`BUS_COUNTS`]; otherwise what
/// differs.
///
/// # Errors
/// A sentence naming the first field that differs.
pub fn compare_metrics(bus: &Value, reference: &Value) -> Result<(), String> {
    if bus["scenario"] != reference["scenario"] {
        return Err("the scenario differs".to_owned());
    }
    let (Some(a), Some(b)) = (bus["runs"][0].as_object(), reference["runs"][0].as_object()) else {
        return Err("no run in the metrics".to_owned());
    };
    for (k, v) in b {
        if k == "frames" {
            for c in ["references_accepted", "references_missing"] {
                if a.get(k).map(|f| &f[c]) != Some(&v[c]) {
                    return Err(format!("frames.{c} differs"));
                }
            }
            continue;
        }
        if k == "bus" {
            for c in BUS_COUNTS {
                if a.get(k).map(|f| &f[c]) != Some(&v[c]) {
                    return Err(format!("bus.{c} differs"));
                }
            }
            continue;
        }
        match a.get(k) {
            Some(w) if w == v => {}
            Some(w) => return Err(format!("{k} differs:\nover the bus: {w}\nin-process: {v}")),
            None => return Err(format!("{k} missing")),
        }
    }
    if a.len() != b.len() {
        return Err("the runs have different keys".to_owned());
    }
    Ok(())
}

/// Ok when two trace CSV texts are identical line for line; otherwise the first line that
/// differs (1-based), or that their lengths differ.
///
/// # Errors
/// A sentence naming the line.
pub fn compare_traces(bus: &str, reference: &str) -> Result<(), String> {
    if let Some((i, (l, r))) = bus
        .lines()
        .zip(reference.lines())
        .enumerate()
        .find(|(_, (l, r))| l != r)
    {
        return Err(format!(
            "line {} differs from the in-process run:\nover the bus: {l}\nin-process: {r}",
            i + 1
        ));
    }
    let (n, m) = (bus.lines().count(), reference.lines().count());
    if n != m {
        return Err(format!("{n} lines, the in-process run {m}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_compare_all_but_frame_totals() {
        let a: Value = serde_json::from_str(
            r#"{"scenario":{"n":1},"runs":[{"w":[1.5],"frames":{"sent":10,"references_accepted":5,"references_missing":0}}],"bus":{}}"#,
        )
        .unwrap();
        let mut b = a.clone();
        b["runs"][0]["frames"]["sent"] = 8.into();
        compare_metrics(&a, &b).unwrap();
        b["runs"][0]["w"][0] = 1.5000000000000002.into();
        assert!(compare_metrics(&a, &b).is_err());
        let mut c = a.clone();
        c["runs"][0]["frames"]["references_accepted"] = 4.into();
        assert!(compare_metrics(&a, &c).is_err());
        let mut d = a.clone();
        d["scenario"]["n"] = 2.into();
        assert!(compare_metrics(&a, &d).is_err());
    }

    #[test]
    fn bus_figures_compare_only_their_transport_independent_counts() {
        let a: Value = serde_json::from_str(
            r#"{"scenario":{},"runs":[{"bus":{"interface":"slcan0","wall_s":52.1,"frames_received":3332,"periods":3300,"references_accepted":3300,"references_missing":0,"references_stale":0,"frames_rejected":0}}]}"#,
        )
        .unwrap();
        let mut b = a.clone();
        b["runs"][0]["bus"]["interface"] = "memory".into();
        b["runs"][0]["bus"]["wall_s"] = 0.16.into();
        b["runs"][0]["bus"]["frames_received"] = 3300.into();
        compare_metrics(&a, &b).unwrap();
        for c in BUS_COUNTS {
            let mut d = b.clone();
            d["runs"][0]["bus"][c] = 1.into();
            assert_eq!(
                compare_metrics(&a, &d),
                Err(format!("bus.{c} differs")),
                "{c}"
            );
        }
    }

    #[test]
    fn traces_must_match_line_for_line_and_in_length() {
        assert_eq!(compare_traces("t,x\n0,1\n", "t,x\n0,1\n"), Ok(()));
        let err = compare_traces("t,x\n0,1\n", "t,x\n0,2\n").unwrap_err();
        assert!(err.starts_with("line 2 differs"), "{err}");
        let err = compare_traces("t,x\n0,1\n", "t,x\n0,1\n1,1\n").unwrap_err();
        assert_eq!(err, "2 lines, the in-process run 3");
    }
}
