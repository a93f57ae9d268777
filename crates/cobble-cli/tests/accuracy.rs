//! Per-method accuracy and soft self-shadows, asserted; bench figures the
//! docs cannot drift from.
//!
//! What it checks, with `cobble bench --validation` (the log must be clean:
//! without a Vulkan driver the bench fails, and so does every test here
//! that runs it):
//!
//! - **Accuracy.** The full sweep at 128² (22 hard cases × 9 methods × the
//!   bench's sample counts 8, 16, 32, 64: 528 configurations, one timed
//!   frame) reproduces the committed `docs/bench/accuracy/results.csv`:
//!   hit error (texel p50/p95/p99/max of mip 0), wrong-layer fraction and
//!   depth p99 against `cobble-truth`, the number of pixels measured.
//!   At 128² no pixel of `minify` is inside its LOD band (the bench
//!   measures none there), so `minify` is run again at 256² against
//!   `docs/bench/accuracy/minify-256.csv`. `exact` and `exact-soft` put no
//!   pixel on a wrong layer on any case (0 exactly, independently of the
//!   table), each case measured on some pixels.
//! - **Soft self-shadows.** The visibility error against the exact hard
//!   shadow (mean, p99) of every method on every case (each hard case has
//!   a light; `light-1/3/5` are the low suns) reproduces the table, and
//!   `exact`'s mean is at most 0.01 on every case.
//! - **The rest of the row** (height samples per pixel, FLIP, ray checks)
//!   reproduces the table, and `cobble bench --quick` reproduces every
//!   column but the timings (`gpu_ms`, `ns_per_pixel`, `update_ms`) of the
//!   committed `docs/bench/quick/results.csv`.
//! - **Docs.** The figures `docs/speed-vs-error.md` quotes per method (the
//!   512² summary and per-case tables, the 128² accuracy table, the quick
//!   table) are those of the committed CSVs, to the digits printed.
//! - `cobble bench --out` under a regular file exits 2 naming the path,
//!   with nothing written.
//!
//! Tolerances. Against the committed tables: 0. On lavapipe the error
//! columns are deterministic: two runs of the sweep, of `minify` at 256²
//! and of `--quick` gave identical CSVs but for the timing columns (and
//! `--quick`'s error columns were identical across builds), and the bench
//! prints 4–5 decimals (wrong layer to 1e-5, finer than one pixel: at most
//! 16 384 are measured at 128²), so a change of a hit or a shadow moves a
//! printed digit while rounding noise, of which there is none, would need
//! a tolerance. The figures are regenerated with `tools/bench-docs.sh
//! docs/bench accuracy quick docs`. Doc against CSV: half a unit of the
//! last digit the doc prints (it rounds). `exact`'s visibility bound 0.01:
//! its hits are exact and its shadow is the exact hard shadow up to f32
//! rounding at shadow edges (0.004 at most in the table), while the soft
//! methods are at 0.05–0.8 on the light cases.
//!
//! The whole sweep runs once (shared by the tests): about 35 s alone on the
//! 2-core lavapipe machine, `minify` at 256² about 7 s, the whole file
//! 40–70 s.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// Every method, and whether it takes a sample count (from the README).
const METHODS: [(&str, bool); 9] = [
    ("bump", false),
    ("parallax", false),
    ("steep", true),
    ("relief", true),
    ("pom", true),
    ("pom-dxsdk", true),
    ("pom-secant", true),
    ("exact", false),
    ("exact-soft", false),
];
/// The bench's default sample counts.
const SAMPLES: [u32; 4] = [8, 16, 32, 64];

const GEOMETRY: [&str; 7] = [
    "pixels",
    "texel_p50",
    "texel_p95",
    "texel_p99",
    "texel_max",
    "wrong_layer",
    "depth_p99",
];
const SHADOW: [&str; 2] = ["visibility_mean", "visibility_p99"];
const REST: [&str; 5] = [
    "steps_mean",
    "flip_mean",
    "ray_diff_max",
    "ray_undrawn",
    "flip_reference",
];
const TIMING: [&str; 3] = ["gpu_ms", "ns_per_pixel", "update_ms"];

type Key = (String, String, u32);

/// A bench CSV, rows keyed by (scene, method, samples).
struct Table {
    header: Vec<String>,
    rows: BTreeMap<Key, Vec<String>>,
}

impl Table {
    fn parse(text: &str, what: &str) -> Table {
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .unwrap_or_else(|| panic!("{what}: empty"))
            .split(',')
            .map(String::from)
            .collect();
        let mut rows = BTreeMap::new();
        for l in lines {
            let r: Vec<String> = l.split(',').map(String::from).collect();
            assert_eq!(r.len(), header.len(), "{what}: row {l}");
            let q = r[2].parse().unwrap_or_else(|_| panic!("{what}: row {l}"));
            let key = (r[0].clone(), r[1].clone(), q);
            assert!(rows.insert(key, r).is_none(), "{what}: duplicate row {l}");
        }
        Table { header, rows }
    }

    fn read(path: &Path) -> Table {
        let text =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Table::parse(&text, &path.display().to_string())
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    fn num(&self, key: &Key, name: &str) -> f64 {
        let v = &self.rows[key][self.col(name)];
        v.parse()
            .unwrap_or_else(|_| panic!("{key:?}: {name} = {v} is not a number"))
    }
}

fn committed(rel: &str) -> Table {
    Table::read(&Path::new(ROOT).join(rel))
}

fn cobble(args: &[&str]) -> Output {
    crate::common::cobble()
        .args(args)
        .output()
        .expect("run cobble")
}

/// Runs `cobble bench --validation ARGS --out <tmp>/NAME` and reads its
/// CSV; the run must succeed with a clean validation log.
fn bench(name: &str, args: &[&str]) -> Table {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("accuracy")
        .join(name);
    let _ = std::fs::remove_dir_all(&out);
    let mut all = vec!["bench", "--validation"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let o = cobble(&all);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "cobble {all:?} failed:\n{err}");
    assert!(
        err.contains("validation: 0 errors, 0 warnings"),
        "cobble {all:?}: the validation log is not clean:\n{err}"
    );
    Table::read(&out.join("results.csv"))
}

/// The full sweep at 128², run once for every test of this file.
fn sweep() -> &'static Table {
    static SWEEP: OnceLock<Table> = OnceLock::new();
    SWEEP.get_or_init(|| {
        let scenes = format!("{ROOT}/data/hardcases");
        bench(
            "sweep",
            &["--scenes", &scenes, "--size", "128", "--frames", "1"],
        )
    })
}

/// `minify` at 256², run once.
fn minify() -> &'static Table {
    static MINIFY: OnceLock<Table> = OnceLock::new();
    MINIFY.get_or_init(|| {
        let scene = format!("{ROOT}/data/hardcases/minify.toml");
        bench(
            "minify",
            &["--scenes", &scene, "--size", "256", "--frames", "1"],
        )
    })
}

/// The rows of `a` and `b` that measured a pixel (no key in both).
fn measured(a: &Table, b: &Table) -> Table {
    assert_eq!(a.header, b.header, "the two CSVs' columns differ");
    let mut rows = BTreeMap::new();
    for t in [a, b] {
        for (k, r) in &t.rows {
            if t.num(k, "pixels") > 0.0 {
                assert!(
                    rows.insert(k.clone(), r.clone()).is_none(),
                    "{k:?} measured twice"
                );
            }
        }
    }
    Table {
        header: a.header.clone(),
        rows,
    }
}

/// Asserts that the sweep and the `minify` run reproduce their committed
/// tables in `columns`.
fn assert_both_reproduce(columns: &[&str], claim: &str) {
    assert_reproduces(
        sweep(),
        &committed("docs/bench/accuracy/results.csv"),
        columns,
        &format!("{claim} (128²)"),
    );
    assert_reproduces(
        minify(),
        &committed("docs/bench/accuracy/minify-256.csv"),
        columns,
        &format!("{claim} (minify at 256²)"),
    );
}

/// Asserts that `run` has the rows of `table` and equal `columns` in each
/// (numbers compared as numbers, tolerance 0); `claim` names what fails.
fn assert_reproduces(run: &Table, table: &Table, columns: &[&str], claim: &str) {
    let (a, b): (BTreeSet<&Key>, BTreeSet<&Key>) =
        (run.rows.keys().collect(), table.rows.keys().collect());
    assert_eq!(
        a, b,
        "{claim}: the run's configurations differ from the committed table's"
    );
    let mut bad = Vec::new();
    let mut methods = BTreeSet::new();
    for key in table.rows.keys() {
        for &c in columns {
            let (x, y) = (&run.rows[key][run.col(c)], &table.rows[key][table.col(c)]);
            let same = match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => x == y,
                _ => x == y,
            };
            if !same {
                methods.insert(key.1.as_str());
                bad.push(format!(
                    "{} {} q{}: {c} table {y}, now {x}",
                    key.0, key.1, key.2
                ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{claim}: {} figure(s) of {methods:?} differ from the committed table (tolerance 0), e.g.\n{}",
        bad.len(),
        bad.iter().take(25).cloned().collect::<Vec<_>>().join("\n")
    );
}

fn hard_cases() -> BTreeSet<String> {
    std::fs::read_dir(Path::new(ROOT).join("data/hardcases"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect()
}

/// The committed table covers every hard case × method × sample count of
/// the bench, at 128².
#[test]
fn accuracy_table_covers_every_case_method_and_sample_count() {
    let t = committed("docs/bench/accuracy/results.csv");
    let mut want = BTreeSet::new();
    for case in hard_cases() {
        for (m, sampled) in METHODS {
            let qs: &[u32] = if sampled { &SAMPLES } else { &[1] };
            for &q in qs {
                want.insert((case.clone(), m.to_string(), q));
            }
        }
    }
    assert_eq!(want.len(), 22 * 24, "the hard-case suite changed size");
    let have: BTreeSet<Key> = t.rows.keys().cloned().collect();
    assert_eq!(
        have, want,
        "docs/bench/accuracy/results.csv must hold every hard case × method × q"
    );
    let m = committed("docs/bench/accuracy/minify-256.csv");
    let minify: BTreeSet<Key> = want.iter().filter(|k| k.0 == "minify").cloned().collect();
    assert_eq!(
        m.rows.keys().cloned().collect::<BTreeSet<Key>>(),
        minify,
        "docs/bench/accuracy/minify-256.csv must hold minify × method × q"
    );
    let all = measured(&t, &m);
    let cases: BTreeSet<&str> = all.rows.keys().map(|k| k.0.as_str()).collect();
    assert_eq!(
        cases.len(),
        hard_cases().len(),
        "every hard case must be measured on some pixels at 128² or 256²: {cases:?}"
    );
    for (table, size) in [(&t, 128.0), (&m, 256.0)] {
        for key in table.rows.keys() {
            assert_eq!(
                (table.num(key, "width"), table.num(key, "height")),
                (size, size),
                "the accuracy tables are at 128² (minify 256²): {key:?}"
            );
        }
    }
}

#[test]
fn every_method_hits_as_in_the_committed_table() {
    assert_both_reproduce(
        &GEOMETRY,
        "per-method accuracy (wrong layer, texel p50-max, depth p99) on every hard case",
    );
}

#[test]
fn exact_tier_puts_no_pixel_on_a_wrong_layer() {
    let run = &measured(sweep(), minify());
    for m in ["exact", "exact-soft"] {
        let rows: Vec<&Key> = run.rows.keys().filter(|k| k.1 == m).collect();
        assert_eq!(rows.len(), hard_cases().len(), "{m}: one row per hard case");
        for k in rows {
            let wl = run.num(k, "wrong_layer");
            assert_eq!(
                wl, 0.0,
                "{m} must put no pixel on a wrong layer: {} has {wl}",
                k.0
            );
        }
    }
}

#[test]
fn soft_shadows_match_the_committed_table() {
    assert_both_reproduce(
        &SHADOW,
        "soft self-shadow visibility error (mean, p99) against the exact hard shadow",
    );
}

#[test]
fn exact_shadow_is_within_0_01_of_the_hard_shadow() {
    let run = &measured(sweep(), minify());
    let rows: Vec<&Key> = run.rows.keys().filter(|k| k.1 == "exact").collect();
    assert_eq!(rows.len(), hard_cases().len());
    for k in rows {
        let v = run.num(k, "visibility_mean");
        assert!(
            v <= 0.01,
            "exact's mean visibility error against the exact hard shadow must be ≤ 0.01: {} has {v}",
            k.0
        );
    }
}

#[test]
fn the_rest_of_each_row_matches_the_committed_table() {
    assert_both_reproduce(&REST, "height samples per pixel, FLIP and the ray checks");
}

#[test]
fn quick_bench_matches_the_committed_csv() {
    let scenes = format!("{ROOT}/data/hardcases");
    let run = bench("quick", &["--quick", "--scenes", &scenes]);
    let table = committed("docs/bench/quick/results.csv");
    assert_eq!(run.header, table.header, "the bench's CSV columns changed");
    let cols: Vec<&str> = table
        .header
        .iter()
        .map(String::as_str)
        .filter(|c| !TIMING.contains(c))
        .collect();
    assert_eq!(cols.len(), table.header.len() - TIMING.len());
    assert_reproduces(
        &run,
        &table,
        &cols,
        "`cobble bench --quick` reproduces every column but the timings",
    );
}

/// A Markdown table: its header cells and rows of cells.
struct Md {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn cells(line: &str) -> Vec<String> {
    let t = line.trim().trim_start_matches('|').trim_end_matches('|');
    t.split('|').map(|c| c.trim().replace("**", "")).collect()
}

/// The first table after the line starting with `after` in `doc`.
fn md_table(doc: &str, after: &str) -> Md {
    let start = doc
        .find(after)
        .unwrap_or_else(|| panic!("docs/speed-vs-error.md: no {after:?}"));
    let mut lines = doc[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'));
    let header = cells(lines.next().expect("table header"));
    let rows = lines.skip(1).map(cells).collect();
    Md { header, rows }
}

impl Md {
    fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }
}

/// A printed number (a trailing `%` divides by 100) and half a unit of its
/// last digit, on the same scale.
fn printed(s: &str) -> (f64, f64) {
    let (t, scale) = match s.trim().strip_suffix('%') {
        Some(t) => (t, 0.01),
        None => (s.trim(), 1.0),
    };
    let v: f64 = t
        .parse()
        .unwrap_or_else(|_| panic!("{s:?} is not a number"));
    let digits = t.split('.').nth(1).map_or(0, str::len) as i32;
    (v * scale, 0.5 * 10f64.powi(-digits) * scale + 1e-12)
}

/// `truth` on the scale of the printed `cell` (a percentage if it is one).
fn as_printed(cell: &str, truth: f64) -> String {
    if cell.trim().ends_with('%') {
        format!("{:.4}%", 100.0 * truth)
    } else {
        format!("{truth:.6}")
    }
}

fn docs() -> String {
    std::fs::read_to_string(Path::new(ROOT).join("docs/speed-vs-error.md")).unwrap()
}

fn q_of(cell: &str) -> u32 {
    if cell == "–" {
        1
    } else {
        cell.parse().unwrap_or_else(|_| panic!("q {cell:?}"))
    }
}

/// Checks a per-method summary table of the doc (rows `method | q | …`)
/// against `csv`: the same (method, q) rows, and every column it has of
/// mean / worst wrong layer, mean p99, mean visibility error and the light
/// cases' visibility error.
fn check_summary(md: &Md, csv: &Table, what: &str) {
    let mut groups: BTreeMap<(String, u32), Vec<&Key>> = BTreeMap::new();
    for k in csv.rows.keys() {
        groups.entry((k.1.clone(), k.2)).or_default().push(k);
    }
    let (mc, qc) = (md.col("method").unwrap(), md.col("q").unwrap());
    let doc_keys: BTreeSet<(String, u32)> = md
        .rows
        .iter()
        .map(|r| (r[mc].clone(), q_of(&r[qc])))
        .collect();
    let csv_keys: BTreeSet<(String, u32)> = groups.keys().cloned().collect();
    assert_eq!(
        doc_keys, csv_keys,
        "{what}: the doc's rows are not the CSV's (method, q)"
    );
    let mean =
        |ks: &[&Key], c: &str| ks.iter().map(|k| csv.num(k, c)).sum::<f64>() / ks.len() as f64;
    let mut bad = Vec::new();
    let mut check = |row: &str, col: &str, cell: &str, truth: f64| {
        let (v, tol) = printed(cell);
        if (v - truth).abs() > tol {
            bad.push(format!(
                "{row}, {col}: doc {cell}, CSV {}",
                as_printed(cell, truth)
            ));
        }
    };
    for r in &md.rows {
        let key = (r[mc].clone(), q_of(&r[qc]));
        let ks = &groups[&key];
        let row = format!("{} {}", key.0, r[qc]);
        if let Some(c) = md.col("mean wrong layer") {
            check(&row, "mean wrong layer", &r[c], mean(ks, "wrong_layer"));
        }
        if let Some(c) = md.col("worst wrong layer") {
            let (value, case) = r[c].split_once(" (").expect("worst: `x% (case)`");
            let case = case.trim_end_matches(')');
            let worst = ks
                .iter()
                .map(|k| csv.num(k, "wrong_layer"))
                .fold(0.0, f64::max);
            check(&row, "worst wrong layer", value, worst);
            let named = ks
                .iter()
                .find(|k| k.0 == case)
                .unwrap_or_else(|| panic!("{what}: {row}: no case {case}"));
            check(
                &row,
                "worst wrong layer's case",
                value,
                csv.num(named, "wrong_layer"),
            );
        }
        if let Some(c) = md.col("mean p99 (texels)") {
            check(&row, "mean p99", &r[c], mean(ks, "texel_p99"));
        }
        if let Some(c) = md.col("mean visibility error") {
            check(
                &row,
                "mean visibility error",
                &r[c],
                mean(ks, "visibility_mean"),
            );
        }
        if let Some(c) = md.col("visibility error light-1 · light-3 · light-5") {
            let parts: Vec<&str> = r[c].split(" · ").collect();
            assert_eq!(parts.len(), 3, "{what}: {row}: {}", r[c]);
            for (case, cell) in ["light-1", "light-3", "light-5"].iter().zip(parts) {
                let k = ks.iter().find(|k| k.0 == *case).unwrap();
                check(&row, case, cell, csv.num(k, "visibility_mean"));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{what}: the doc quotes figures the CSV does not hold:\n{}",
        bad.join("\n")
    );
}

#[test]
fn docs_quote_the_accuracy_table() {
    let doc = docs();
    let md = md_table(&doc, "<!-- begin accuracy ");
    assert!(
        md.rows.len() == 24,
        "the accuracy table has one row per method and q"
    );
    let csv = measured(
        &committed("docs/bench/accuracy/results.csv"),
        &committed("docs/bench/accuracy/minify-256.csv"),
    );
    check_summary(
        &md,
        &csv,
        "docs/speed-vs-error.md's accuracy table against docs/bench/accuracy/*.csv",
    );
}

#[test]
fn docs_quote_the_512_summary_and_per_case_tables() {
    let doc = docs();
    let csv = committed("docs/bench/hardcases/results.csv");
    check_summary(
        &md_table(&doc, "## Summary over all hard cases"),
        &csv,
        "docs/speed-vs-error.md's summary against docs/bench/hardcases/results.csv",
    );
    // Per case: `wrong layer / visibility error` at q 32 (one setting for
    // the methods without a sample count).
    let md = md_table(&doc, "## Per case (wrong layer / visibility error");
    let mut bad = Vec::new();
    for r in &md.rows {
        for (c, m) in md.header.iter().enumerate().skip(1) {
            let sampled = METHODS
                .iter()
                .find(|x| x.0 == m)
                .unwrap_or_else(|| panic!("method {m}"))
                .1;
            let key = (r[0].clone(), m.clone(), if sampled { 32 } else { 1 });
            let (wl, vis) = r[c].split_once(" / ").expect("`x% / y`");
            for (cell, col) in [(wl, "wrong_layer"), (vis, "visibility_mean")] {
                let (v, tol) = printed(cell);
                let truth = csv.num(&key, col);
                if (v - truth).abs() > tol {
                    bad.push(format!(
                        "{} {m}: {col} doc {cell}, CSV {}",
                        r[0],
                        as_printed(cell, truth)
                    ));
                }
            }
        }
    }
    assert_eq!(
        md.rows.len(),
        22,
        "the per-case table has one row per hard case"
    );
    assert!(
        bad.is_empty(),
        "docs/speed-vs-error.md's per-case table against docs/bench/hardcases/results.csv:\n{}",
        bad.join("\n")
    );
}

#[test]
fn docs_quote_the_quick_csv() {
    let doc = docs();
    let md = md_table(&doc, "<!-- begin quick ");
    let csv = committed("docs/bench/quick/results.csv");
    assert_eq!(
        md.rows.len(),
        csv.rows.len(),
        "the quick table has one row per CSV row"
    );
    let mut bad = Vec::new();
    for r in &md.rows {
        let key = (r[0].clone(), r[1].clone(), q_of(&r[2]));
        assert!(
            csv.rows.contains_key(&key),
            "docs quote a quick row the CSV lacks: {key:?}"
        );
        for (name, col) in [
            ("texel p99", "texel_p99"),
            ("wrong layer", "wrong_layer"),
            ("visibility error", "visibility_mean"),
            ("FLIP", "flip_mean"),
        ] {
            let cell = &r[md.col(name).expect(name)];
            let (v, tol) = printed(cell);
            let truth = csv.num(&key, col);
            if (v - truth).abs() > tol {
                bad.push(format!(
                    "{key:?} {name}: doc {cell}, CSV {}",
                    as_printed(cell, truth)
                ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "docs/speed-vs-error.md's quick table against docs/bench/quick/results.csv:\n{}",
        bad.join("\n")
    );
}

/// `--out` under a regular file is a usage error (exit 2) naming the path,
/// for the sweep and for `--lights`, and nothing is written.
#[test]
fn bench_out_under_a_file_exits_2_and_writes_nothing() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("accuracy-bad-out");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("plain-file");
    std::fs::write(&file, "x").unwrap();
    let out = file.join("sub");
    let scenes = format!("{ROOT}/data/hardcases");
    for extra in [
        &["--quick", "--scenes", &scenes][..],
        &["--lights", "--size", "64", "--frames", "1"],
    ] {
        let mut args = vec!["bench"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let o = cobble(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(2),
            "cobble {args:?} must exit 2 (usage error):\n{err}"
        );
        assert!(
            err.contains("--out")
                && err.contains(out.to_str().unwrap())
                && err.contains("not a directory"),
            "cobble {args:?}: the message must name --out, the path and why:\n{err}"
        );
        assert!(
            o.stdout.is_empty(),
            "cobble {args:?} ran before failing:\n{}",
            String::from_utf8_lossy(&o.stdout)
        );
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            left,
            vec![std::ffi::OsString::from("plain-file")],
            "cobble {args:?} wrote something"
        );
        assert_eq!(
            std::fs::read(&file).unwrap(),
            b"x",
            "cobble {args:?} changed the file"
        );
    }
}
