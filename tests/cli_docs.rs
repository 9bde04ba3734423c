//! docs/cli.md is the binary's own `--help` text for every subcommand (written by
//! scripts/cli-docs.sh): an option added or changed without regenerating the page fails here.

use std::process::Command;

#[test]
fn docs_cli_md_is_the_binarys_help() {
    let page = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/cli.md"))
        .expect("docs/cli.md");
    for cmd in [
        "info",
        "estimate",
        "normals",
        "smooth",
        "render",
        "demo",
        "bench accuracy",
        "bench export",
        "bench clouds",
        "bench stability",
    ] {
        let mut args: Vec<&str> = cmd.split(' ').collect();
        args.push("--help");
        let out = Command::new(env!("CARGO_BIN_EXE_curvest"))
            .args(&args)
            .output()
            .expect("run curvest");
        assert!(out.status.success(), "curvest {cmd} --help failed");
        let help = String::from_utf8(out.stdout).expect("utf-8 help");
        let block = format!("## `curvest {cmd}`\n\n```text\n{help}```\n");
        assert!(
            page.contains(&block),
            "docs/cli.md is not current for `curvest {cmd}`: run scripts/cli-docs.sh"
        );
    }
}
