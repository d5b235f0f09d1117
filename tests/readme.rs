//! The README's promises: the commands of its "figures" section write exactly the files
//! committed under `out/`, and nothing else is there.

use std::path::Path;
use std::process::Command;

/// The `cdpr-boundary …` lines of the first `sh` block after the heading `## The figures in `out/``.
fn figure_commands() -> Vec<Vec<String>> {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let at = readme
        .find("## The figures in `out/`")
        .expect("README has a figures section");
    let rest = &readme[at..];
    let start = rest.find("```sh\n").unwrap() + 6;
    let block = &rest[start..start + rest[start..].find("```").unwrap()];
    block
        .lines()
        .filter(|l| l.starts_with("cdpr-boundary "))
        .map(|l| l.split_whitespace().skip(1).map(String::from).collect())
        .collect()
}

#[test]
fn readme_figure_commands_write_exactly_out() {
    let cmds = figure_commands();
    assert!(cmds.len() >= 3, "{cmds:?}");
    assert_eq!(
        cmds[0],
        ["slice", "--z", "-0.05"],
        "the figures start with the README's first command, as it is"
    );
    let d = std::env::temp_dir().join(format!("cdpr-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    for args in &cmds {
        let o = Command::new(env!("CARGO_BIN_EXE_cdpr-boundary"))
            .current_dir(&d)
            .args(args)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("out");
    let names = |dir: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        names(&committed),
        names(&d.join("out")),
        "out/ holds exactly the README's figures"
    );
    for name in names(&committed) {
        let want = std::fs::read(committed.join(&name)).unwrap();
        let got = std::fs::read(d.join("out").join(&name)).unwrap();
        // Byte for byte: no timing is written by default, so the README's first command
        // (`slice --z -0.05`, the first line here) leaves a clean checkout.
        assert!(
            want == got,
            "out/{name} is not what the README's command writes; regenerate it with the commands of the README's figures section"
        );
    }
}
