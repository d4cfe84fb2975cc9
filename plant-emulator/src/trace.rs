//! A run's time series and its column table: one list of channels drives the [`Trace`]
//! struct's fields, the CSV and `.out` headers ([`COLUMNS`]), the row writer and the tests.
//!
//! Each channel has a field (`torque_lss_knm`), a name (`torque_lss`), a unit (`kN-m`) and a
//! description. Output headers are `name [unit]` (pyDatView and OpenFAST read units from the
//! brackets); units are ASCII as OpenFAST writes them (`kN-m`, `N-m`, `-` for a pure
//! number). One unit per quantity kind and shaft: low-speed-shaft (rotor-side) torques in
//! kN-m, the paper's unit for the load; generator-side torques in N-m, the protocol's; speeds
//! in rpm; power in kW; time in s.

use std::io::{self, Write};

/// One channel of the trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// The [`Trace`] field.
    pub field: &'static str,
    /// The channel name in output headers and `--channels`.
    pub name: &'static str,
    /// The unit, ASCII (`-` for none).
    pub unit: &'static str,
    /// What the channel is.
    pub description: &'static str,
}

impl Column {
    /// The header cell: `name [unit]`.
    pub fn header(&self) -> String {
        format!("{} [{}]", self.name, self.unit)
    }
}

macro_rules! trace_columns {
    ($( $(#[doc = $doc:literal])+ $field:ident : $ty:ty, $name:literal, $unit:literal; )+) => {
        /// Time series of a run, one sample per control period. Its fields and the output
        /// columns come from one table ([`COLUMNS`], same order).
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct Trace {
            /// Sample period (the control period), s.
            pub dt_s: f64,
            $( $(#[doc = $doc])+ pub $field: Vec<$ty>, )+
        }

        /// Every channel, in output order.
        pub const COLUMNS: &[Column] = &[
            $( Column {
                field: stringify!($field),
                name: $name,
                unit: $unit,
                description: concat!($($doc),+),
            }, )+
        ];

        impl Trace {
            /// An empty trace with room for `samples` samples per column (a run knows its
            /// length: no column is copied while it grows).
            pub fn with_capacity(dt_s: f64, samples: usize) -> Self {
                Self {
                    dt_s,
                    $( $field: Vec::with_capacity(samples), )+
                }
            }

            /// Samples traced so far.
            pub fn len(&self) -> usize {
                self.time_s.len()
            }

            /// Whether no sample was traced.
            pub fn is_empty(&self) -> bool {
                self.time_s.is_empty()
            }

            /// Length of each column, in [`COLUMNS`] order (all equal in a consistent trace).
            pub fn column_lengths(&self) -> Vec<usize> {
                vec![$( self.$field.len() ),+]
            }

            /// Writes sample `i` of column `c` ([`COLUMNS`] index) in Rust's shortest
            /// round-trip form (`{}`).
            ///
            /// # Panics
            /// When `i` is out of range or `c >= COLUMNS.len()`.
            pub fn write_value(&self, w: &mut dyn Write, c: usize, i: usize) -> io::Result<()> {
                let mut k = 0usize;
                $(
                    if c == k {
                        return write!(w, "{}", self.$field[i]);
                    }
                    k += 1;
                )+
                panic!("column {c} of {k}")
            }

            /// Writes every `every`-th sample (at least 1) of `columns` ([`COLUMNS`]
            /// indices), one row per line, the values separated by `separator` (`,` for the
            /// CSV, tab for the `.out` file): the one row writer of every text output.
            ///
            /// # Panics
            /// When a column index is `>= COLUMNS.len()`.
            pub fn write_rows(
                &self,
                w: &mut dyn Write,
                every: usize,
                columns: &[usize],
                separator: u8,
            ) -> io::Result<()> {
                for i in (0..self.len()).step_by(every.max(1)) {
                    for (n, &c) in columns.iter().enumerate() {
                        if n > 0 {
                            w.write_all(&[separator])?;
                        }
                        self.write_value(w, c, i)?;
                    }
                    w.write_all(b"\n")?;
                }
                Ok(())
            }

            /// Sample `i` of column `c` as `f64`.
            ///
            /// # Panics
            /// As [`Trace::write_value`].
            pub fn value(&self, c: usize, i: usize) -> f64 {
                let mut k = 0usize;
                $(
                    if c == k {
                        return f64::from(self.$field[i]);
                    }
                    k += 1;
                )+
                panic!("column {c} of {k}")
            }
        }
    };
}

trace_columns! {
    /// Time at the start of each period, s.
    time_s: f64, "time", "s";
    /// Hub-height wind speed, m/s.
    wind_m_s: f64, "wind", "m/s";
    /// Rotor speed, rpm.
    rotor_speed_rpm: f64, "rotor_speed", "rpm";
    /// Generator speed, rpm.
    gen_speed_rpm: f64, "gen_speed", "rpm";
    /// Low-speed-shaft torque τ_opp (the paper's load), kN·m.
    torque_lss_knm: f64, "torque_lss", "kN-m";
    /// Aerodynamic torque, kN·m.
    torque_aero_knm: f64, "torque_aero", "kN-m";
    /// Electromagnetic torque (generator side, braking positive), N·m.
    torque_em_nm: f64, "torque_em", "N-m";
    /// Torque reference received by the plant (generator side), N·m.
    torque_ref_nm: f64, "torque_ref", "N-m";
    /// Compensating torque τ_comp reported by the controller, N·m.
    torque_comp_nm: f64, "torque_comp", "N-m";
    /// Power into the grid, mean over the period, kW.
    power_kw: f64, "power", "kW";
    /// VIC level reported by the controller (0 zero, 1 medium, 2 high).
    vic_level: u8, "vic_level", "-";
}

impl Trace {
    /// The first difference to the bit between two traces, described (`"power_kw[17]: 1.5
    /// vs 1.25"`, `"dt_s: …"`, or a column's lengths): `None` when every column holds the same
    /// samples with the same bits. The determinism tests' comparison.
    ///
    /// ```
    /// use plant_emulator::trace::Trace;
    /// let mut a = Trace::default();
    /// a.time_s = vec![0.0, 1e-3];
    /// a.power_kw = vec![1.5, 1.5];
    /// let mut b = a.clone();
    /// assert_eq!(a.first_bit_difference(&b), None);
    /// b.power_kw[1] = 1.25;
    /// assert_eq!(a.first_bit_difference(&b).as_deref(), Some("power_kw[1]: 1.5 vs 1.25"));
    /// b.power_kw.push(0.0);
    /// assert_eq!(a.first_bit_difference(&b).as_deref(), Some("power_kw: 2 vs 3 samples"));
    /// b = a.clone();
    /// b.power_kw[0] = -0.0 * 1.5; // same value as 0.0, other bits: still a difference
    /// a.power_kw[0] = 0.0;
    /// assert!(a.first_bit_difference(&b).is_some());
    /// ```
    pub fn first_bit_difference(&self, other: &Trace) -> Option<String> {
        if self.dt_s.to_bits() != other.dt_s.to_bits() {
            return Some(format!("dt_s: {} vs {}", self.dt_s, other.dt_s));
        }
        let lengths = self
            .column_lengths()
            .into_iter()
            .zip(other.column_lengths());
        for (c, (column, (n, m))) in COLUMNS.iter().zip(lengths).enumerate() {
            if n != m {
                return Some(format!("{}: {n} vs {m} samples", column.field));
            }
            let (a, b) = (|i| self.value(c, i), |i| other.value(c, i));
            if let Some(i) = (0..n).find(|&i| a(i).to_bits() != b(i).to_bits()) {
                return Some(format!("{}[{i}]: {} vs {}", column.field, a(i), b(i)));
            }
        }
        None
    }
}

/// Why a `--channels` list was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown channel `{name}`; the channels are: {known}")]
pub struct UnknownChannel {
    /// The name given.
    pub name: String,
    /// Every channel name, comma separated.
    pub known: String,
}

/// The column indices of a comma-separated channel list (names as in [`COLUMNS`]), in the
/// order given; `time` is always first (added when missing). `None` selects every column.
///
/// ```
/// use plant_emulator::trace::{COLUMNS, select};
/// let c = select(Some("torque_lss,power")).unwrap();
/// let names: Vec<_> = c.iter().map(|&i| COLUMNS[i].name).collect();
/// assert_eq!(names, ["time", "torque_lss", "power"]);
/// assert!(select(Some("torque")).is_err());
/// ```
///
/// # Errors
/// [`UnknownChannel`] naming the first unknown name and listing the known ones.
pub fn select(list: Option<&str>) -> Result<Vec<usize>, UnknownChannel> {
    let Some(list) = list else {
        return Ok((0..COLUMNS.len()).collect());
    };
    let mut out = vec![0];
    for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let i = COLUMNS
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| UnknownChannel {
                name: name.to_owned(),
                known: COLUMNS
                    .iter()
                    .map(|c| c.name)
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        if !out.contains(&i) {
            out.push(i);
        }
    }
    Ok(out)
}
