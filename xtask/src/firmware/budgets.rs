//! The firmware budgets file (`controller/firmware/budgets.toml`), the checked figures and
//! the table printed beside them.

use std::collections::BTreeMap;

use anyhow::{Context, Result};

/// One checked figure: what it is, where it came from, its budget.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Check {
    /// Name as printed, for example `step.worst_instructions`.
    pub name: String,
    /// Measured value.
    pub value: u64,
    /// Budget the value must not exceed, or `None` for information only.
    pub budget: Option<u64>,
    /// Long-term goal printed beside it (information only).
    pub goal: Option<u64>,
}

impl Check {
    /// True when there is a budget and the value is over it.
    pub fn over(&self) -> bool {
        self.budget.is_some_and(|b| self.value > b)
    }
}

/// The budgets file, parsed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Budgets {
    /// `[step] worst_instructions`.
    pub step_worst_instructions: u64,
    /// `[step] goal_worst_instructions`.
    pub step_goal_worst_instructions: u64,
    /// `[stack] max_bytes`.
    pub stack_max_bytes: u64,
    /// `[image] flash_bytes`.
    pub flash_bytes: u64,
    /// `[image] ram_bytes`.
    pub ram_bytes: u64,
}

impl Budgets {
    /// Parses the budgets file; every key is required and must be a non-negative integer.
    pub fn parse(text: &str) -> Result<Self> {
        let table: toml::Table = text.parse().context("budgets file is not valid TOML")?;
        let get = |section: &str, key: &str| -> Result<u64> {
            let value = table
                .get(section)
                .and_then(|s| s.get(key))
                .with_context(|| format!("budgets file: missing `[{section}] {key}`"))?;
            value
                .as_integer()
                .and_then(|v| u64::try_from(v).ok())
                .with_context(|| {
                    format!("budgets file: `[{section}] {key}` must be a non-negative integer")
                })
        };
        Ok(Self {
            step_worst_instructions: get("step", "worst_instructions")?,
            step_goal_worst_instructions: get("step", "goal_worst_instructions")?,
            stack_max_bytes: get("stack", "max_bytes")?,
            flash_bytes: get("image", "flash_bytes")?,
            ram_bytes: get("image", "ram_bytes")?,
        })
    }
}

/// The checks from the harness figures, the image sizes and the budgets.
pub fn checks(
    figures: &BTreeMap<String, u64>,
    sizes: &[(&str, bool, u64, u64)],
    budgets: &Budgets,
) -> Result<Vec<Check>> {
    let figure = |name: &str| {
        figures
            .get(name)
            .copied()
            .with_context(|| format!("the harness did not print `figure {name}`"))
    };
    let mut out = vec![
        Check {
            name: "step.worst_instructions".into(),
            value: figure("step.worst_instructions")?,
            budget: Some(budgets.step_worst_instructions),
            goal: Some(budgets.step_goal_worst_instructions),
        },
        Check {
            name: "stack.control_path_bytes".into(),
            value: figure("stack.control_path_bytes")?,
            budget: Some(budgets.stack_max_bytes),
            goal: None,
        },
    ];
    for &(image, gated, flash, ram) in sizes {
        out.push(Check {
            name: format!("{image}.flash_bytes"),
            value: flash,
            budget: gated.then_some(budgets.flash_bytes),
            goal: None,
        });
        out.push(Check {
            name: format!("{image}.ram_bytes"),
            value: ram,
            budget: gated.then_some(budgets.ram_bytes),
            goal: None,
        });
    }
    for (name, value) in figures {
        if !out.iter().any(|c| &c.name == name) {
            out.push(Check {
                name: name.clone(),
                value: *value,
                budget: None,
                goal: None,
            });
        }
    }
    Ok(out)
}

/// The table printed on every run.
pub fn report(checks: &[Check]) -> String {
    let mut s = format!(
        "{:<40} {:>10} {:>10}  {}\n",
        "figure", "measured", "budget", "verdict"
    );
    for c in checks {
        let budget = c.budget.map_or_else(|| "-".to_owned(), |b| b.to_string());
        let mut verdict = match c.budget {
            None => "info".to_owned(),
            Some(_) if c.over() => "OVER BUDGET".to_owned(),
            Some(_) => "ok".to_owned(),
        };
        if let Some(goal) = c.goal {
            let met = if c.value <= goal { "met" } else { "not met" };
            verdict.push_str(&format!(" (long-term goal {goal}: {met})"));
        }
        s.push_str(&format!(
            "{:<40} {:>10} {:>10}  {verdict}\n",
            c.name, c.value, budget
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const BUDGETS: &str = "[step]\nworst_instructions = 400\ngoal_worst_instructions = 200\n\
                           [stack]\nmax_bytes = 2048\n[image]\nflash_bytes = 32768\n\
                           ram_bytes = 8192\n";

    #[test]
    fn budgets_parse_and_name_a_missing_key() {
        let b = Budgets::parse(BUDGETS).unwrap();
        assert_eq!(b.step_worst_instructions, 400, "parsed {b:?}");
        assert_eq!(b.ram_bytes, 8192, "parsed {b:?}");
        let err = Budgets::parse(&BUDGETS.replace("max_bytes = 2048\n", ""))
            .unwrap_err()
            .to_string();
        assert!(err.contains("[stack] max_bytes"), "error was: {err}");
        let err = Budgets::parse(&BUDGETS.replace("8192", "-1"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("non-negative"), "error was: {err}");
    }

    #[test]
    fn over_budget_is_reported_and_goal_is_information() {
        let budgets = Budgets::parse(BUDGETS).unwrap();
        let mut figures = BTreeMap::new();
        figures.insert("step.worst_instructions".to_owned(), 401);
        figures.insert("stack.control_path_bytes".to_owned(), 100);
        figures.insert("decode.median_instructions".to_owned(), 50);
        let sizes = [
            ("control-loop", true, 20_000, 9000),
            ("qemu", false, 40_000, 9000),
        ];
        let checks = checks(&figures, &sizes, &budgets).unwrap();
        let over: Vec<&str> = checks
            .iter()
            .filter(|c| c.over())
            .map(|c| c.name.as_str())
            .collect();
        assert_eq!(
            over,
            ["step.worst_instructions", "control-loop.ram_bytes"],
            "{checks:?}"
        );
        let table = report(&checks);
        assert!(table.contains("OVER BUDGET"), "table:\n{table}");
        assert!(
            table.contains("long-term goal 200: not met"),
            "table:\n{table}"
        );
        assert!(
            table.contains("decode.median_instructions"),
            "table:\n{table}"
        );
        figures.remove("stack.control_path_bytes");
        assert!(super::checks(&figures, &[], &budgets).is_err());
    }
}
