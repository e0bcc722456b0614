//! `paracord cell` checks a cell and its missions: the ring cell prints its route table,
//! its missions and draws its map (exit 0); a missions file with an unknown station is
//! refused naming the file, line and key (exit 1) and draws nothing.

use std::path::PathBuf;
use std::process::Command;

const PARACORD: &str = env!("CARGO_BIN_EXE_paracord");

fn cells() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/cells")
}

#[test]
fn cell_prints_routes_and_missions_and_draws_the_map() {
    let out_dir = std::env::temp_dir().join(format!("paracord-cli-cell-{}", std::process::id()));
    let out = Command::new(PARACORD)
        .arg("cell")
        .arg(cells().join("ring-cell.toml"))
        .arg("--missions")
        .arg(cells().join("ring-cell.missions.toml"))
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("6 robots on the route map ring-cell"),
        "{stdout}"
    );
    // Downstream one spur, two lanes and the next spur; upstream all the way round.
    let row = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("P1 "))
        .unwrap();
    assert!(row.contains(" 5.48 ") && row.contains(" 8.48 "), "{row}");
    assert!(
        stdout.contains("the longest 34.45 m, from P2 to P1"),
        "{stdout}"
    );
    assert!(
        stdout.contains("missions: 48 (r1 8, r2 8, r3 8, r4 8, r5 8, r6 8)"),
        "{stdout}"
    );
    for ext in ["svg", "png"] {
        let f = out_dir.join(format!("cell-ring-cell.{ext}"));
        assert!(
            std::fs::metadata(&f)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{}",
            f.display()
        );
    }
    std::fs::remove_dir_all(&out_dir).unwrap();
}

#[test]
fn cell_refuses_a_mission_to_a_node_that_is_no_station() {
    let dir = std::env::temp_dir().join(format!("paracord-cli-cell-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missions = dir.join("bad.missions.toml");
    std::fs::write(
        &missions,
        "[[mission]]\nat = 2.0\nrobot = \"r1\"\nto = \"S2\"\n",
    )
    .unwrap();
    let out = Command::new(PARACORD)
        .arg("cell")
        .arg(cells().join("ring-cell.toml"))
        .arg("--missions")
        .arg(&missions)
        .arg("--out")
        .arg(dir.join("figures"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("bad.missions.toml:4:6: mission[0].to: \"S2\" is not a station"),
        "{stderr}"
    );
    assert!(!dir.join("figures").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
