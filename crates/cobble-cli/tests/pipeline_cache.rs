//! The pipeline cache kept between runs (`src/pipeline_disk.rs`,
//! docs/architecture.md, "Pipeline cache"): a run saves the driver's cache
//! data behind cobble's header, the next run starts from it; a file that is
//! corrupt, truncated, made elsewhere or not a file at all starts an empty
//! cache and is replaced; several processes at once leave one whole file;
//! an empty `COBBLE_CACHE_DIR` turns it off. Every run renders the same
//! picture with a clean validation log.

use std::path::{Path, PathBuf};
use std::process::Output;

/// A fresh directory for one test's cache.
fn fresh(name: &str) -> PathBuf {
    crate::common::fresh_dir("pipeline-cache-tests", name)
}

/// `cobble render --timings` of the default scene at 64² with its cache
/// in `cache` (a string: empty turns the cache off), writing `out`.
fn render(cache: &str, out: &Path) -> Output {
    let o = crate::common::cobble()
        .env("COBBLE_CACHE_DIR", cache)
        .args([
            "render",
            "--validation",
            "--timings",
            "--width",
            "64",
            "--height",
            "64",
            "--out",
        ])
        .arg(out)
        .output()
        .expect("run cobble");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
    o
}

/// What the `prepare` line says the run started from.
fn start(o: &Output) -> String {
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out
        .lines()
        .find(|l| l.starts_with("prepare "))
        .unwrap_or_else(|| panic!("no prepare line: {out}"));
    line.split("pipeline cache ")
        .nth(1)
        .unwrap_or_default()
        .to_string()
}

/// The one cache file in `dir`.
fn file_in(dir: &Path) -> PathBuf {
    let files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "one file, no leftovers: {files:?}");
    let f = files[0].clone();
    let name = f.file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.starts_with("pipelines-") && name.ends_with(".bin"),
        "{name}"
    );
    f
}

#[test]
fn a_run_starts_from_what_the_last_one_saved() {
    let dir = fresh("warm");
    let cache = dir.to_string_lossy().into_owned();
    let (a, b) = (dir.join("../warm-a.png"), dir.join("../warm-b.png"));
    let first = render(&cache, &a);
    assert_eq!(start(&first), "cold (no file)");
    let bytes = std::fs::read(file_in(&dir)).unwrap();
    assert_eq!(&bytes[..8], b"COBBLEPC");
    let second = render(&cache, &b);
    assert!(start(&second).starts_with("warm ("), "{}", start(&second));
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "same picture"
    );
}

#[test]
fn bad_files_start_empty_and_are_replaced() {
    let dir = fresh("bad");
    let cache = dir.to_string_lossy().into_owned();
    let out = dir.join("../bad.png");
    render(&cache, &out);
    let path = file_in(&dir);
    let good = std::fs::read(&path).unwrap();
    let flip = |at: usize| {
        let mut b = good.clone();
        b[at] ^= 0x5a;
        b
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty", Vec::new(), "not a cobble pipeline cache"),
        (
            "noise",
            (0..4096u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
                .collect(),
            "not a cobble",
        ),
        (
            "truncated",
            good[..good.len() - 1].to_vec(),
            "bytes of data where the header says",
        ),
        ("header only", good[..40].to_vec(), "not a cobble"),
        ("corrupt data", flip(good.len() - 1), "checksum mismatch"),
        ("another device", flip(16), "another device or driver"),
        ("another build", flip(40), "another build's shaders"),
        ("another version", flip(8), "envelope version"),
    ];
    for (what, bytes, why) in cases {
        std::fs::write(&path, &bytes).unwrap();
        let o = render(&cache, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(start(&o).starts_with("cold ("), "{what}: {}", start(&o));
        assert!(
            err.contains(why) && err.contains("starting empty"),
            "{what}: {err}"
        );
        assert_eq!(
            std::fs::read(file_in(&dir)).unwrap(),
            good,
            "{what}: rewritten whole"
        );
    }
    // A directory where the file goes: the run goes on without reading or
    // writing it.
    std::fs::remove_file(&path).unwrap();
    std::fs::create_dir(&path).unwrap();
    let o = render(&cache, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("not a regular file") && err.contains("cannot write"),
        "{err}"
    );
}

#[test]
fn processes_at_once_leave_one_whole_file() {
    let dir = fresh("racing");
    let cache = dir.to_string_lossy().into_owned();
    let handles: Vec<_> = (0..4)
        .map(|i| {
            let cache = cache.clone();
            let out = dir.join(format!("../racing-{i}.png"));
            std::thread::spawn(move || render(&cache, &out))
        })
        .collect();
    for h in handles {
        h.join().expect("a run");
    }
    let o = render(&cache, &dir.join("../racing-after.png"));
    assert!(start(&o).starts_with("warm ("), "{}", start(&o));
    file_in(&dir);
}

#[test]
fn an_empty_cache_dir_turns_it_off() {
    let dir = fresh("off");
    let o = render("", &dir.join("off.png"));
    assert_eq!(start(&o), "off");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "only the picture"
    );
}
