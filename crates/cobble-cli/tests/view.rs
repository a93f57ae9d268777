//! The desktop viewer in a real window: each test starts a private Xvfb
//! server and runs `cobble view` on it with the validation layers on.
//! Xvfb missing is a failure that says how to install it, never a pass.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// A private X server, killed on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        // Display numbers: a range per test process, one number per try
        // (tests in this process run in parallel and must not race for
        // one); the server is ours once its lock file holds its pid.
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let base = 200 + (std::process::id() % 400) * 16;
        for _ in 0..64 {
            let n = base + NEXT.fetch_add(1, Ordering::SeqCst);
            let lock = PathBuf::from(format!("/tmp/.X{n}-lock"));
            if lock.exists() {
                continue;
            }
            let child = Command::new("Xvfb")
                .args([
                    &format!(":{n}"),
                    "-screen",
                    "0",
                    "1600x1200x24",
                    "-nolisten",
                    "tcp",
                ])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn();
            let mut child = match child {
                Ok(c) => c,
                Err(e) => panic!(
                    "cannot start Xvfb ({e}): the viewer tests need it; run ./tools/setup-debian.sh"
                ),
            };
            let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
            let pid = child.id().to_string();
            let ours = |lock: &Path| std::fs::read_to_string(lock).is_ok_and(|t| t.trim() == pid);
            let start = Instant::now();
            let mut ready = false;
            while start.elapsed() < Duration::from_secs(20) {
                if let Ok(Some(_)) = child.try_wait() {
                    break; // display taken: try the next
                }
                if socket.exists() && ours(&lock) {
                    ready = true;
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            if ready {
                return Xvfb {
                    child,
                    display: format!(":{n}"),
                };
            }
            let _ = child.kill();
            let _ = child.wait();
        }
        panic!("no free X display found for Xvfb");
    }

    fn cobble(&self, args: &[&str]) -> Output {
        crate::common::cobble()
            .args(args)
            .env("DISPLAY", &self.display)
            .env_remove("WAYLAND_DISPLAY")
            // No session bus: a file dialog (the desktop portal) can never
            // wait for a person.
            .env_remove("DBUS_SESSION_BUS_ADDRESS")
            .output()
            .expect("run cobble")
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SIGTERM lets Xvfb remove its lock file and socket; SIGKILL only
        // if it does not go.
        let pid = self.child.id().to_string();
        let _ = Command::new("kill").args(["-TERM", &pid]).status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("view");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn clean(o: &Output) {
    let err = stderr(o);
    assert!(o.status.success(), "exit {:?}: {err}", o.status);
    assert!(err.contains("validation: 0 errors, 0 warnings"), "{err}");
}

fn rgb(path: &Path) -> image::RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8()
}

fn mean_flip(a: &image::RgbImage, b: &image::RgbImage) -> f32 {
    assert_eq!(a.dimensions(), b.dimensions());
    let (w, h) = a.dimensions();
    let fa = nv_flip::FlipImageRgb8::with_data(w, h, a.as_raw());
    let fb = nv_flip::FlipImageRgb8::with_data(w, h, b.as_raw());
    let err = nv_flip::flip(fa, fb, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let pool = nv_flip::FlipPool::from_image(&err);
    pool.mean()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What the viewer shows (panel off) is the offscreen render of the same
/// scene and size, and the golden the offscreen tests use.
#[test]
fn screenshot_after_30_frames_matches_the_golden() {
    let x = Xvfb::start();
    let shot = tmp("sidewalk-view.png");
    let o = x.cobble(&[
        "view",
        "--validation",
        "--frames",
        "30",
        "--width",
        "256",
        "--height",
        "256",
        "--set",
        "panel=off",
        "--screenshot",
        shot.to_str().unwrap(),
    ]);
    clean(&o);
    let golden = rgb(&root().join("tests/goldens/sidewalk.png"));
    let f = mean_flip(&rgb(&shot), &golden);
    eprintln!("viewer vs golden: mean FLIP {f:.5}");
    assert!(f < 0.005, "viewer vs golden: mean FLIP {f}");

    let render = tmp("sidewalk-render.png");
    let r = x.cobble(&[
        "render",
        "--width",
        "256",
        "--height",
        "256",
        "--out",
        render.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let (a, b) = (rgb(&shot), rgb(&render));
    let max = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(p, q)| p.abs_diff(*q))
        .max()
        .unwrap();
    eprintln!("viewer vs render: max channel difference {max}");
    assert!(max <= 1, "viewer vs render: max channel difference {max}");
}

#[test]
fn resize_storm_and_minimise_are_clean() {
    let x = Xvfb::start();
    let o = x.cobble(&[
        "view",
        "--validation",
        "--frames",
        "3",
        "--width",
        "320",
        "--height",
        "240",
        "--resize-storm",
    ]);
    clean(&o);
}

/// A scripted panel edit goes through the panel's model: the picture
/// changes where the edit says, and the panel itself is drawn, with the
/// scene's viewport beside it: the part of the window right of the panel
/// is the offscreen render of that rectangle's size (within the
/// rasteriser's rounding at the rectangle's offset, and its first two
/// columns left out for the panel's border).
#[test]
fn scripted_panel_edits_change_the_picture() {
    let x = Xvfb::start();
    let run = |name: &str, sets: &[&str]| {
        let shot = tmp(name);
        let mut args = vec![
            "view",
            "--validation",
            "--frames",
            "4",
            "--width",
            "512",
            "--height",
            "256",
            "--builtin",
            "plane",
            "--screenshot",
            shot.to_str().unwrap(),
        ];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = x.cobble(&args);
        clean(&o);
        (rgb(&shot), stderr(&o))
    };
    let (base, _) = run("base.png", &["panel=off"]);
    let (flat, _) = run("flat.png", &["panel=off", "depth_scale=0@2"]);
    let (steps, _) = run("steps.png", &["panel=off", "debug_view=steps@1"]);
    let (panel, log) = run("panel.png", &[]);
    let f = mean_flip(&base, &flat);
    assert!(
        f > 0.02,
        "depth scale 0 barely changed the picture: FLIP {f}"
    );
    let f = mean_flip(&base, &steps);
    assert!(
        f > 0.05,
        "the steps view barely changed the picture: FLIP {f}"
    );
    // The panel covers the left side: the scene's viewport starts after it.
    let area: Vec<u32> = log
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("viewer: scene viewport ["))
        .and_then(|l| l.strip_suffix(']'))
        .map(|l| l.split(", ").map(|v| v.parse().unwrap()).collect())
        .unwrap_or_else(|| panic!("no scene viewport in:\n{log}"));
    let [x0, y0, w, h] = [area[0], area[1], area[2], area[3]];
    assert!(
        x0 > 64 && x0 < 400 && y0 == 0 && x0 + w == 512 && h == 256,
        "{area:?}"
    );
    let differs = (0..256)
        .flat_map(|y| (0..64).map(move |x| (x, y)))
        .filter(|(x, y)| base.get_pixel(*x, *y) != panel.get_pixel(*x, *y))
        .count();
    assert!(differs > 1000, "no panel drawn on the left");
    let render = tmp("panel-area-render.png");
    let r = x.cobble(&[
        "render",
        "--builtin",
        "plane",
        "--width",
        &w.to_string(),
        "--height",
        &h.to_string(),
        "--out",
        render.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let render = rgb(&render);
    let mut max = 0u8;
    let mut differing = 0;
    for y in 0..h {
        for x in 2..w {
            let (a, b) = (panel.get_pixel(x0 + x, y), render.get_pixel(x, y));
            let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
            max = max.max(d);
            differing += (d > 0) as u32;
        }
    }
    eprintln!("scene beside the panel vs render: {differing} pixels differ, by up to {max}");
    assert!(
        max <= 2 && differing <= w * h / 100,
        "the scene beside the panel is not the render of its size: {differing} pixels, up to {max}"
    );
}

#[test]
fn bad_view_arguments_exit_2_before_a_window() {
    let x = Xvfb::start();
    for args in [
        vec!["view", "--set", "nonsense=1", "--frames", "1"],
        vec!["view", "--set", "depth_scale=nan", "--frames", "1"],
        vec!["view", "--present", "sometimes"],
        vec!["view", "--frames", "0"],
        vec!["view", "--width", "0"],
        vec!["view", "no/such/scene.toml"],
    ] {
        let o = x.cobble(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    // No display at all: a clear error, exit 2.
    let o = crate::common::cobble()
        .args(["view", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("display"), "{}", stderr(&o));
}

/// The viewer's fixed clock: frame k of `--frames` is the instant k / fps,
/// the one `render --time` draws, so the animated scene's last frame in
/// the window is the offscreen frame at that time.
#[test]
fn animated_viewer_frame_is_the_render_at_that_time() {
    viewer_frame_is_the_render(
        "data/scenes/animated-sidewalk.toml",
        ("13", "24"),
        "0.5",
        "0.25",
    );
}

/// A skinned glTF character (the bending bar of `tools/gltfgen`) animates
/// in the window: its frame at 1 s is the offscreen render at 1 s, and
/// differs from the one at 0.5 s.
#[test]
fn skinned_gltf_animates_in_the_viewer() {
    viewer_frame_is_the_render("data/gltf/bar.gltf", ("25", "24"), "1", "0.5");
}

/// `scene` viewed for `frames` frames at `fps` (validation on) ends on the
/// picture `render --time same` draws, and not on the one at `other`.
fn viewer_frame_is_the_render(scene: &str, (frames, fps): (&str, &str), same: &str, other: &str) {
    let x = Xvfb::start();
    let scene = root().join(scene);
    let scene = scene.to_str().unwrap();
    let tag = Path::new(scene)
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .to_string();
    let shot = tmp(&format!("{tag}-view.png"));
    clean(&x.cobble(&[
        "view",
        scene,
        "--validation",
        "--frames",
        frames,
        "--fps",
        fps,
        "--width",
        "192",
        "--height",
        "128",
        "--set",
        "panel=off",
        "--screenshot",
        shot.to_str().unwrap(),
    ]));
    let at = |t: &str| {
        let out = tmp(&format!("{tag}-{t}.png"));
        let o = x.cobble(&[
            "render",
            scene,
            "--time",
            t,
            "--width",
            "192",
            "--height",
            "128",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        rgb(&out)
    };
    let view = rgb(&shot);
    let max = |a: &image::RgbImage, b: &image::RgbImage| {
        a.as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(p, q)| p.abs_diff(*q))
            .max()
            .unwrap()
    };
    let same_frame = at(same);
    assert!(
        max(&view, &same_frame) <= 1,
        "{tag}: frame {frames} at {fps} fps is not t = {same}"
    );
    let other_frame = at(other);
    assert!(
        max(&view, &other_frame) > 16,
        "{tag}: the scene did not move between {other} and {same} s"
    );
}

/// The file dialog (`--set dialog=1`, as Ctrl+O and the panel's `open…`)
/// on a desktop without a file-dialog portal says so and leaves the scene
/// as it was: the run is clean and its last frame is the frame without it.
#[test]
fn a_file_dialog_without_a_portal_keeps_the_scene() {
    let x = Xvfb::start();
    let shot = |name: &str, sets: &[&str]| {
        let out = tmp(name);
        let mut args = vec!["view", "--validation", "--frames", "6", "--width", "192"];
        args.extend(["--height", "128", "--set", "panel=off", "--screenshot"]);
        args.push(out.to_str().unwrap());
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = x.cobble(&args);
        clean(&o);
        (rgb(&out), stderr(&o))
    };
    let (plain, _) = shot("dialog-none.png", &[]);
    let (asked, log) = shot("dialog-asked.png", &["dialog=1@2"]);
    assert!(log.contains("viewer: no file opened"), "{log}");
    assert_eq!(plain, asked, "the dialog changed the scene");
}

/// A scene file of the plane with depth scale `depth` (the camera and
/// lights the same whatever `depth`).
fn plane_scene(path: &Path, depth: f32) {
    let text = format!(
        "[camera]\nposition = [0.0, 1.2, 1.4]\ntarget = [0.0, 0.0, 0.0]\n\
         [[lights]]\ndirection = [-0.5, 0.7, 0.4]\n\
         [materials.m]\nheight = \"builtin:cobblestone\"\ndepth_scale = {depth}\n\
         [[objects]]\nmesh = \"plane\"\nsize = 2\nmaterial = \"m\"\n"
    );
    // Written beside and renamed: the viewer never reads half a file.
    let part = path.with_extension("part");
    std::fs::write(&part, text).unwrap();
    std::fs::rename(&part, path).unwrap();
}

/// Opening a file (what a drop on the window does; `--set open=`) shows
/// that scene as the viewer started on it shows it, and a change of the
/// scene file on disk is reloaded (the camera kept) into the picture of
/// the changed file; a file that does not load leaves the scene as it was.
#[test]
fn opened_and_changed_files_are_shown() {
    let x = Xvfb::start();
    let dir = tmp("reload");
    std::fs::create_dir_all(&dir).unwrap();
    let (a, b) = (dir.join("a.toml"), dir.join("b.toml"));
    plane_scene(&a, 0.02);
    plane_scene(&b, 0.1);
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[camera]\nposition = 1\n").unwrap();
    let view = |scene: &Path, shot: &Path, sets: &[String]| {
        let mut args = vec![
            "view".to_string(),
            scene.display().to_string(),
            "--validation".into(),
            "--frames".into(),
            "12".into(),
            "--width".into(),
            "256".into(),
            "--height".into(),
            "192".into(),
            "--set".into(),
            "panel=off".into(),
            "--screenshot".into(),
            shot.display().to_string(),
        ];
        for s in sets {
            args.extend(["--set".to_string(), s.clone()]);
        }
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = x.cobble(&refs);
        clean(&o);
        stderr(&o)
    };
    let direct = tmp("reload-b.png");
    view(&b, &direct, &[]);
    let opened = tmp("reload-opened.png");
    let log = view(
        &a,
        &opened,
        &[
            format!("open={}@3", bad.display()),
            format!("open={}@5", b.display()),
        ],
    );
    assert!(log.contains("bad.toml not loaded"), "{log}");
    assert!(log.contains("viewer: opened"), "{log}");
    assert_eq!(rgb(&opened), rgb(&direct), "the opened file's picture");
    let a_shot = tmp("reload-a.png");
    view(&a, &a_shot, &[]);
    assert!(
        mean_flip(&rgb(&a_shot), &rgb(&direct)) > 0.01,
        "a and b look alike"
    );

    // A change on disk while the viewer runs: a long run, the file
    // rewritten once the viewer says it watches it.
    let live = dir.join("live.toml");
    plane_scene(&live, 0.02);
    let shot = tmp("reload-live.png");
    let mut child = crate::common::cobble()
        .args([
            "view",
            live.to_str().unwrap(),
            "--validation",
            "--frames",
            "400",
        ])
        .args(["--width", "256", "--height", "192", "--set", "panel=off"])
        .args(["--screenshot", shot.to_str().unwrap()])
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut log = String::new();
    let mut line = String::new();
    use std::io::BufRead;
    while err.read_line(&mut line).unwrap() > 0 {
        log.push_str(&line);
        if line.contains("viewer: watching") {
            // Watched: change the file.
            plane_scene(&live, 0.1);
        }
        line.clear();
    }
    let status = child.wait().unwrap();
    assert!(status.success(), "{log}");
    assert!(log.contains("validation: 0 errors, 0 warnings"), "{log}");
    assert!(log.contains("viewer: reloaded"), "{log}");
    // Frame 400 of b's content from live's (equal) camera.
    let at_400 = tmp("reload-b-400.png");
    let o = x.cobble(&[
        "view",
        b.to_str().unwrap(),
        "--frames",
        "400",
        "--width",
        "256",
        "--height",
        "192",
        "--set",
        "panel=off",
        "--screenshot",
        at_400.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rgb(&shot), rgb(&at_400), "the reloaded file's picture");
}
