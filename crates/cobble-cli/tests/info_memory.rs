//! `cobble info SCENE`: bytes per texel of each material's images, checked
//! against the formats of `src/texture.rs` (height R8 or R16 UNORM from the
//! source, normal RGBA8, albedo RGBA8 sRGB, all with full mip chains; no
//! max pyramid, which only the exact tier reads and `info` prepares for
//! the default method).

/// Σ over a full mip chain of an n × n map (n a power of two) of the
/// level's texels, per mip-0 texel: 1 + 1/4 + … + 1/n².
fn full_chain(n: u32) -> f64 {
    (0..=n.trailing_zeros())
        .map(|l| 0.25f64.powi(l as i32))
        .sum()
}

/// The number after `key` and before " B/texel" (or ";") in `line`.
fn figure(line: &str, key: &str) -> f64 {
    let rest = &line[line.find(key).unwrap_or_else(|| panic!("no {key}: {line}")) + key.len()..];
    rest.split([' ', ';'])
        .find(|w| !w.is_empty())
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{key} in {line}"))
}

#[test]
fn info_reports_bytes_per_texel_of_the_default_scene() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/scenes/sidewalk.toml"
    );
    let o = crate::common::cobble()
        .args(["info", scene, "--validation"])
        .output()
        .expect("run cobble");
    let text = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
    // The default scene: both materials use `builtin:cobblestone`, a 512²
    // 16-bit height map (R16, 2 B), a derived RGBA8 normal (4 B) and an
    // RGBA8 albedo (4 B), each with 10 levels; no max pyramid.
    let chain = full_chain(512);
    let (height, normal, albedo) = (2.0 * chain, 4.0 * chain, 4.0 * chain);
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("bytes per texel"))
        .collect();
    assert_eq!(lines.len(), 2, "{text}");
    for line in lines {
        assert!(line.contains("512×512 (262144-texel) height map"), "{line}");
        let close = |key: &str, want: f64| {
            let got = figure(line, key);
            assert!(
                (got - want).abs() < 0.005,
                "{key} {got} ≠ {want:.3}: {line}"
            );
        };
        close("height R16", height);
        close("normal RGBA8", normal);
        // Height + normal: (2 + 4) × 4/3 ≈ 8.00 B/texel.
        close("=", height + normal);
        close("albedo RGBA8 sRGB", albedo);
        assert!(line.contains("no max pyramid"), "{line}");
        close("total", height + normal + albedo);
        // The figures add up to the renderer's own byte count.
        assert!(!line.contains("renderer reports"), "{line}");
    }
}

/// `compression = "bc"`: BC4 height (8 bytes per 4×4 block) and BC5
/// normal (16) with mips down to 4×4, 2.00 B/texel for both.
#[test]
fn info_reports_two_bytes_per_texel_with_block_compression() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/perf/typical-bc.toml"
    );
    let o = crate::common::cobble()
        .args(["info", scene, "--validation"])
        .output()
        .expect("run cobble");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = text
        .lines()
        .find(|l| l.contains("bytes per texel"))
        .unwrap_or_else(|| panic!("{text}"));
    // Levels 512² … 4²: 128² + 64² + … + 1² blocks per 512² texels.
    let blocks: f64 = (0..8).map(|l| 0.25f64.powi(l) / 16.0).sum();
    let close = |key: &str, want: f64| {
        let got = figure(line, key);
        assert!(
            (got - want).abs() < 0.005,
            "{key} {got} ≠ {want:.3}: {line}"
        );
    };
    close("height BC4", 8.0 * blocks);
    close("normal BC5", 16.0 * blocks);
    close("=", 24.0 * blocks);
    assert!(figure(line, "=") <= 2.0, "{line}");
    assert!(!line.contains("renderer reports"), "{line}");
}
