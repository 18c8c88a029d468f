//! `vibrobot models [--json]`: the robots of the library, by name.

use vibrobot_core::robots;

use crate::failure::Failure;

/// Arguments of `vibrobot models`.
#[derive(clap::Args)]
pub struct ModelsArgs {
    /// Print a JSON list of objects with `name` and `summary`.
    #[arg(long)]
    json: bool,
}

/// `vibrobot models`.
pub fn models(args: ModelsArgs) -> Result<(), Failure> {
    if args.json {
        let list: Vec<serde_json::Value> = robots::all()
            .map(|r| serde_json::json!({ "name": r.name(), "summary": r.summary() }))
            .collect();
        println!("{}", serde_json::Value::Array(list));
    } else {
        let width = robots::all().map(|r| r.name().len()).max().unwrap_or(0);
        for r in robots::all() {
            println!("{:<width$}  {}", r.name(), r.summary());
        }
    }
    Ok(())
}
