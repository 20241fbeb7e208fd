//! Compile-fail cases, one per class of bad DSL input, each with its expected
//! diagnostic in `tests/ui/*.stderr`. The text depends on the compiler version: these
//! files are made with the workspace's stable toolchain (`TRYBUILD=overwrite` to
//! regenerate after reviewing a change).

#[test]
fn bad_plants_fail_to_compile_with_pointed_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
