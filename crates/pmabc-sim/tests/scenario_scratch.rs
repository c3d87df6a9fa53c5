use pmabc_sim::scenario::*;
#[test]
fn show() {
    let s = builtin("S2").unwrap().scenario();
    println!("{}", s.to_commented_toml(PrintStyle::Inherit));
    let t = s.to_commented_toml(PrintStyle::Explicit);
    std::fs::write("/tmp/s2_explicit.toml", &t).unwrap();
    let back = Scenario::from_toml(&t).map_err(|e| e.to_string()).unwrap();
    assert_eq!(back.resolve().unwrap(), s.resolve().unwrap());
}
