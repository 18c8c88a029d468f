//! `vibrobot params [--model NAME]`: a robot's parameters, grouped, with their meanings,
//! defaults and units (the robot's own table).

use vibrobot_core::params::Group;
use vibrobot_core::Params;

use crate::failure::Failure;

/// Arguments of `vibrobot params`.
#[derive(clap::Args)]
pub struct ParamsArgs {
    /// Robot whose parameters to list (as listed by `vibrobot models`) [default: paper].
    #[arg(long = "model", value_name = "NAME")]
    model: Option<String>,
}

/// `vibrobot params`.
pub fn params(args: ParamsArgs) -> Result<(), Failure> {
    let p = match &args.model {
        Some(name) => Params::of(name).map_err(|e| Failure::Input(e.into()))?,
        None => Params::default(),
    };
    print!("{}", listing(&p));
    Ok(())
}

/// The table: one line per key, in the groups' order ([`Group::ALL`]), each group in the
/// table's order.
fn listing(p: &Params) -> String {
    let mut out = format!("{:<8} {:<58} {:>9}  unit\n", "key", "meaning", "default");
    for group in Group::ALL {
        for s in p.table().iter().filter(|s| s.group == group) {
            out.push_str(&format!(
                "{:<8} {:<58} {:>9}  {}\n",
                s.key, s.meaning, s.default, s.unit
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rear_stop_is_listed_with_the_springs() {
        let text = listing(&Params::of("two-sided").unwrap());
        let line = |key: &str| {
            text.lines()
                .position(|l| l.starts_with(&format!("{key} ")))
                .unwrap_or_else(|| panic!("{key} listed"))
        };
        assert!(
            line("ratio") < line("delta2") && line("mu2") < line("F"),
            "{text}"
        );
        assert_eq!(text.lines().count(), 1 + 23);
    }
}
