//! Which compensating controller runs: one [`Strategy`], with its name and its status code.

/// Which compensating controller runs. Its [`Strategy::name`] is the one spelling used by the
/// configuration file, the command lines, run labels and file names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum Strategy {
    /// τ_comp = 0: maximum power capture only.
    None,
    /// Stress damper controller.
    Sdc,
    /// Virtual inertia controller.
    Vic,
}

impl Strategy {
    /// Every strategy, in the order runs and tables list them.
    pub const ALL: [Self; 3] = [Self::None, Self::Sdc, Self::Vic];

    /// Two-bit code for the status field (0 none, 1 SDC, 2 VIC).
    pub const fn code(self) -> u8 {
        match self {
            Self::None => 0,
            Self::Sdc => 1,
            Self::Vic => 2,
        }
    }

    /// The name: `none`, `sdc`, `vic`.
    ///
    /// ```
    /// use controller::Strategy;
    /// assert_eq!(Strategy::Vic.name(), "vic");
    /// assert_eq!(Strategy::from_name("sdc"), Some(Strategy::Sdc));
    /// assert_eq!(Strategy::from_name("VIC"), None);
    /// ```
    pub const fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Sdc => "sdc",
            Self::Vic => "vic",
        }
    }

    /// The strategy of a [`Strategy::name`]; `None` for any other text.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl core::fmt::Display for Strategy {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}
