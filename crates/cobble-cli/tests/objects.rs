//! `cobble bench --objects`: 10,000 objects render with the validation
//! layers on (any message fails the run), in a few instanced draws, in
//! less memory than 300 MB, each count measured in a process of its own,
//! with the floor (the spheres seen, as one mesh); the CSV, table and
//! plot are written. Times are reported, not asserted.

use std::path::PathBuf;

fn column(header: &str, row: &str, name: &str) -> f64 {
    let k = header
        .split(',')
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header}"));
    row.split(',').nth(k).unwrap().parse().unwrap()
}

#[test]
fn ten_thousand_objects_render_validated() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("objects-bench");
    let _ = std::fs::remove_dir_all(&dir);
    let o = crate::common::cobble()
        .args(["--validation", "bench", "--objects", "1,10000"])
        .args(["--frames", "2", "--size", "256", "--out"])
        .arg(&dir)
        .output()
        .expect("run cobble");
    let err = String::from_utf8_lossy(&o.stderr);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}\n{err}");
    for n in [1, 10000] {
        let line = format!("{n} objects (validation: 0 errors, 0 warnings): ");
        assert!(err.contains(&line), "{line} in {err}");
    }
    let csv = std::fs::read_to_string(dir.join("objects.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2, "{csv}");
    let (one, many) = (rows[0], rows[1]);
    assert_eq!(column(header, many, "objects"), 10000.0);
    // Every sphere is far: all of them take a coarser level, and the
    // instanced batches are a handful of draws per pass.
    assert_eq!(column(header, many, "coarse_objects"), 10000.0, "{csv}");
    assert!(column(header, many, "draws") <= 4.0, "{csv}");
    assert!(column(header, many, "caster_calls") <= 12.0, "{csv}");
    // They are drawn: more of the image is covered than by one.
    assert!(
        column(header, many, "coverage") > 10.0 * column(header, one, "coverage"),
        "{csv}"
    );
    // The floor: the spheres seen (covering a pixel of the object AOV)
    // drawn as one mesh; some are seen, not more than there are, and the
    // one sphere of N = 1 is what its coverage says.
    let seen = column(header, many, "seen");
    assert!(seen > 0.0 && seen <= 10000.0, "{csv}");
    assert!(column(header, many, "floor_scene_ms") > 0.0, "{csv}");
    let one_seen = column(header, one, "seen");
    assert_eq!(
        one_seen > 0.0,
        column(header, one, "coverage") > 0.0,
        "{csv}"
    );
    let peak = column(header, many, "peak_rss_mb");
    assert!(peak > 0.0 && peak < 300.0, "peak resident memory {peak} MB");
    for f in ["objects.md", "objects.svg"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    assert!(out.contains("| 10000 |"), "{out}");
}

/// docs/speed-vs-error.md quotes the committed run of the bench
/// (`docs/bench/objects/objects.md`, written by `cobble bench --objects
/// … --out docs/bench/objects`) verbatim.
#[test]
fn docs_quote_the_committed_run() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let run = std::fs::read_to_string(root.join("docs/bench/objects/objects.md")).unwrap();
    let table = run.split_once("\n\n").map(|(_, t)| t.trim()).unwrap();
    let doc = std::fs::read_to_string(root.join("docs/speed-vs-error.md")).unwrap();
    assert!(
        doc.contains(table),
        "docs/speed-vs-error.md, \"Many objects\": replace the table by docs/bench/objects/objects.md's"
    );
    let csv = std::fs::read_to_string(root.join("docs/bench/objects/objects.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6, "{csv}");
}
