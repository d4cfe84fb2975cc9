//! Worst case, median and mean of a series of instruction counts, without storing the series.
//!
//! The harness measures thousands of steps but has a few KiB of RAM, so each series keeps a
//! histogram of [`BINS`] bins of [`BIN_WIDTH_INSTRUCTIONS`] (the meter's resolution) plus exact
//! minimum, maximum (with the index of the sample that set it) and sum. The median is read from the
//! histogram as the upper edge of the bin that holds it, so it is exact to one bin width.

/// Width of a histogram bin in instructions (equal to the meter's resolution).
pub const BIN_WIDTH_INSTRUCTIONS: u32 = 4;

/// Number of histogram bins; samples at or above `BINS * BIN_WIDTH_INSTRUCTIONS` go to the last.
pub const BINS: usize = 256;

/// Statistics of one series of instruction counts.
///
/// All-zero when empty, so an array of them in a `static` lives in `.bss` (no flash image).
#[derive(Debug, Clone)]
pub struct Series {
    histogram: [u32; BINS],
    count: u32,
    sum: u64,
    min: u32,
    max: u32,
    max_index: u32,
}

impl Default for Series {
    fn default() -> Self {
        Self::new()
    }
}

impl Series {
    /// An empty series.
    pub const fn new() -> Self {
        Self {
            histogram: [0; BINS],
            count: 0,
            sum: 0,
            min: 0,
            max: 0,
            max_index: 0,
        }
    }

    /// Adds one sample; `index` identifies it (the frame number) for the worst-case report.
    pub fn record(&mut self, index: u32, instructions: u32) {
        let bin = ((instructions / BIN_WIDTH_INSTRUCTIONS) as usize).min(BINS - 1);
        if let Some(slot) = self.histogram.get_mut(bin) {
            *slot = slot.saturating_add(1);
        }
        self.count += 1;
        self.sum += u64::from(instructions);
        if instructions < self.min || self.count == 1 {
            self.min = instructions;
        }
        if instructions > self.max || self.count == 1 {
            self.max = instructions;
            self.max_index = index;
        }
    }

    /// Number of samples.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// Largest sample, or `None` when empty.
    pub fn max(&self) -> Option<u32> {
        (self.count > 0).then_some(self.max)
    }

    /// Index of the largest sample (as given to [`record`](Self::record)).
    pub fn max_index(&self) -> u32 {
        self.max_index
    }

    /// Smallest sample, or `None` when empty.
    pub fn min(&self) -> Option<u32> {
        (self.count > 0).then_some(self.min)
    }

    /// Mean rounded down, or `None` when empty.
    pub fn mean(&self) -> Option<u32> {
        (self.count > 0).then(|| (self.sum / u64::from(self.count)) as u32)
    }

    /// Median to one bin width (the upper edge of the bin holding the middle sample, clamped to
    /// the exact maximum), or `None` when empty.
    pub fn median(&self) -> Option<u32> {
        if self.count == 0 {
            return None;
        }
        let middle = self.count.div_ceil(2);
        let mut seen = 0u32;
        for (bin, &n) in self.histogram.iter().enumerate() {
            seen = seen.saturating_add(n);
            if seen >= middle {
                let upper = (bin as u32 + 1) * BIN_WIDTH_INSTRUCTIONS - 1;
                return Some(upper.min(self.max).max(self.min));
            }
        }
        Some(self.max)
    }
}
