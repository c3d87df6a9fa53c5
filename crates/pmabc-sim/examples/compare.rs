//! Print the comparison table of PMABC (practical, abc), PID and SE(3) on built-in scenarios:
//! `cargo run --release -p pmabc-sim --example compare -- S1 S2` (default: S1 S2 S3).

use pmabc_sim::compare::{compare, Contender};
use pmabc_sim::scenario::builtin;

fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    let names = if names.is_empty() {
        vec!["S1".to_owned(), "S2".to_owned(), "S3".to_owned()]
    } else {
        names
    };
    let mut scenarios = Vec::new();
    for n in &names {
        match builtin(n) {
            Some(b) => scenarios.push(b.scenario()),
            None => {
                eprintln!("error: no built-in scenario `{n}`");
                std::process::exit(2);
            }
        }
    }
    match compare(&scenarios, &Contender::ALL) {
        Ok(t) => print!("{}", t.to_markdown()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
