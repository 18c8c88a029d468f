//! Runs the base case repeatedly (for profilers): `profile_loop [RUNS]`.
use vibrobot_core::{simulate, Params, RunOptions};
fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let p = Params::default();
    let o = RunOptions::default();
    let mut acc = 0.0;
    for _ in 0..runs {
        acc += simulate(&p, &o, &mut ()).unwrap().x2_end;
    }
    println!("{acc}");
}
