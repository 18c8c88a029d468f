//! Runs the base case repeatedly, for profilers and instruction counters:
//! `profile_loop [RUNS] [closed|numeric]`.
use vibrobot_core::hybrid::integrate::EventDriven;
use vibrobot_core::{simulate, Method, Params, RunOptions};
fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(200);
    let closed_form = args.next().is_none_or(|s| s != "numeric");
    let p = Params::default();
    let o = RunOptions {
        method: Method::EventDriven(EventDriven {
            closed_form,
            ..EventDriven::default()
        }),
        steady_periods: None,
    };
    let mut acc = 0.0;
    for _ in 0..runs {
        acc += simulate(&p, &o).unwrap().x2_end;
    }
    println!("{acc}");
}
