//! `sinew compare` on the fox (../shared/data/fox, clip Run): the library comparison against
//! independent recomputations of LBS and DQS, its JSON report, and the binary with its
//! side-by-side picture and its refusals.

use std::path::PathBuf;
use std::process::{Command, Output};

use glam::Vec3;
use sinew::backend::BackendChoice;
use sinew::compare::{fit_model, run_comparison, worst_frame, CompareReport, Method};
use sinew::import::{dqs, lbs};

fn fox() -> PathBuf {
    sinew::assets::path("fox/Fox.glb")
}

fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-compare-cli-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Enclosed volume by signed tetrahedra against the origin, f64 (independent of the crate's).
fn volume(p: &[Vec3], tris: &[[u32; 3]]) -> f64 {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-12)
}

#[test]
fn the_fox_comparison_agrees_with_lbs_and_dqs_recomputed() {
    sinew::require_assets!();
    let fitted = fit_model(&fox(), "Run").expect("the fox data set fits");
    let (asset, model) = (&fitted.asset, &fitted.model);
    let c = run_comparison(asset, model, "Run", 4, BackendChoice::Cpu).unwrap();
    assert_eq!(c.backend, "cpu");
    assert_eq!(c.rows.len(), 4);
    // The glTF's own triangles: the fox has no degenerate or duplicate ones to drop.
    assert_eq!(model.skin.triangles.len(), asset.triangles.len());
    let rest = volume(&asset.positions, &asset.triangles);
    assert!(close(c.rest_volume, rest, 1e-9));
    assert_eq!(c.rest_crossings, 0, "the fox crosses nothing at bind");
    let duration = asset.clip_duration("Run").unwrap();
    for (k, r) in c.rows.iter().enumerate() {
        assert_eq!(r.frame, k);
        assert_eq!(r.time, k as f32 / 4.0 * duration);
        for (name, m, skin) in [
            ("LBS", &r.lbs, lbs::skin_clip(asset, "Run", r.time).unwrap()),
            ("DQS", &r.dqs, dqs::skin_clip(asset, "Run", r.time).unwrap()),
        ] {
            let change = volume(&skin, &asset.triangles) / rest - 1.0;
            assert!(
                close(m.volume_change, change, 1e-9),
                "frame {k} {name}: {} vs {change}",
                m.volume_change
            );
            let crossings = sinew::quality::edge_triangle_crossings(&skin, &asset.triangles);
            assert_eq!(m.crossings, crossings.len(), "frame {k} {name}");
            assert_eq!(
                m.self_intersections,
                sinew::quality::self_intersecting_pairs(&skin, &asset.triangles)
            );
            assert!(m.strain_mean > 0.0 && m.strain_max >= m.strain_mean);
        }
        assert!(r.sinew.volume_change.is_finite() && r.sinew.strain_max >= r.sinew.strain_mean);
    }
    // Frame 0 of the Run, t = 0, measured: LBS -8.53 %, DQS -7.36 % (the clip's worst frames,
    // of 8, lose 8.8 % and 7.4 %: SOURCE.md). DQS loses less than LBS here.
    assert!(c.rows[0].lbs.volume_change < -0.08 && c.rows[0].dqs.volume_change < -0.07);
    assert!(c.rows[0].dqs.volume_change > c.rows[0].lbs.volume_change);
    // The skins kept for pictures are LBS's worst frame's.
    let worst = worst_frame(&c.rows, Method::Lbs).unwrap();
    let kept = c.lbs_worst.as_ref().unwrap();
    assert_eq!(kept.frame, worst.frame);
    assert_eq!(kept.lbs, lbs::skin_clip(asset, "Run", worst.time).unwrap());
    assert_eq!(kept.dqs, dqs::skin_clip(asset, "Run", worst.time).unwrap());
    assert!(close(
        volume(&kept.sinew, &asset.triangles) / rest - 1.0,
        worst.sinew.volume_change,
        1e-9
    ));

    // The report survives JSON.
    let report = CompareReport::new("Fox.glb", "Run", duration, &model.skin, &c);
    let back: CompareReport =
        serde_json::from_str(&serde_json::to_string_pretty(&report).unwrap()).unwrap();
    assert_eq!(back.rows.len(), 4);
    for (a, b) in back.rows.iter().zip(&report.rows) {
        assert_eq!((a.frame, a.time), (b.frame, b.time));
        for m in Method::ALL {
            let (x, y) = (a.of(m), b.of(m));
            assert_eq!(
                (x.crossings, x.self_intersections),
                (y.crossings, y.self_intersections)
            );
            for (u, v) in [
                (x.volume_change, y.volume_change),
                (x.strain_mean, y.strain_mean),
                (x.strain_max, y.strain_max),
            ] {
                assert!(close(u, v, 1e-15), "{u} vs {v}");
            }
        }
    }
    // serde_json parses floats to within one unit in the last place, not always exactly.
    let (bw, rw) = (back.worst.as_ref().unwrap(), report.worst.as_ref().unwrap());
    for (x, y) in [
        (&bw.sinew, &rw.sinew),
        (&bw.lbs, &rw.lbs),
        (&bw.dqs, &rw.dqs),
    ] {
        assert_eq!(
            (x.volume_frame, x.crossings_frame, x.crossings),
            (y.volume_frame, y.crossings_frame, y.crossings)
        );
        assert!(close(x.volume_change, y.volume_change, 1e-15));
    }
    let w = report.worst.as_ref().unwrap();
    assert_eq!(w.lbs.volume_frame, worst.frame);
    assert_eq!((back.vertices, back.triangles), (290, 576));
}

fn sinew(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .output()
        .expect("the sinew binary runs")
}

fn assert_fails(o: &Output, code: i32, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "exit status; stderr:\n{err}");
    assert!(err.contains(needle), "stderr lacks {needle:?}:\n{err}");
    assert!(!err.contains("panicked"), "a panic:\n{err}");
}

/// Pixels of `img` in columns `x0..x1` that are not the background.
fn drawn(img: &image::RgbaImage, x0: u32, x1: u32) -> usize {
    let bg = sinew::render::Palette::default().background;
    (x0..x1)
        .flat_map(|x| (0..img.height()).map(move |y| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0[..3] != bg)
        .count()
}

/// The binary with `--pictures` (needs an adapter: lavapipe, see README) and `--report`.
#[test]
fn sinew_compare_draws_the_three_deformers_side_by_side() {
    sinew::require_assets!();
    let dir = temp_dir("pictures");
    let (report, pictures) = (dir.join("fox.json"), dir.join("pics"));
    let fox = fox();
    let args = [
        "compare",
        fox.to_str().unwrap(),
        "--clip",
        "Run",
        "--frames",
        "4",
        "--backend",
        "cpu",
        "--report",
        report.to_str().unwrap(),
        "--pictures",
        pictures.to_str().unwrap(),
    ];
    let o = sinew(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "stderr:\n{err}");
    // A header, one row per frame and deformer, the summary.
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1 + 4 * 3 + 1, "{out}");
    assert!(lines[1..13]
        .iter()
        .zip(Method::ALL.iter().cycle())
        .all(|(l, m)| l.split_whitespace().nth(2) == Some(m.name())));
    assert!(
        lines[13].starts_with("worst volume change: sinew "),
        "{out}"
    );

    let r: CompareReport =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!((r.clip.as_str(), r.frames, r.rows.len()), ("Run", 4, 4));
    let worst = r.worst.as_ref().unwrap().lbs.volume_frame;
    assert!(err.contains(&format!("frame {worst} ")), "{err}");

    let img = image::open(pictures.join("compare_worst.png"))
        .unwrap()
        .to_rgba8();
    let gap = sinew::render::pictures::SHEET_GAP;
    let w = sinew::app::compare::PANEL_WIDTH;
    assert_eq!((img.width(), img.height()), (3 * w + 2 * gap, 480));
    for (k, m) in Method::ALL.iter().enumerate() {
        let x0 = k as u32 * (w + gap);
        let n = drawn(&img, x0, x0 + w);
        println!("{} panel: {n} pixels drawn", m.name());
        // The fox fills a fair part of its panel (measured: 54k-56k of 307k pixels).
        assert!(n > 30_000, "{} panel: {n} pixels drawn", m.name());
    }

    // The volume and contact terms' correction at the same frame: recomputed here with the CPU
    // reference (terms on and off), its largest as printed, and the picture blue to red.
    let fitted = sinew::compare::fit_model(&fox, "Run").unwrap();
    let worst_time = r.rows[worst].time;
    let pose = sinew::compare::pose_for(&fitted.asset, &fitted.model, "Run", worst_time).unwrap();
    let input = fitted.model.frame_input(&pose);
    let on = sinew::cpu::frame(&fitted.model, &input, None)
        .expect("CPU frame, terms on")
        .positions;
    let mut plain = fitted.model.clone();
    plain.params.volume_projections = 0;
    plain.params.contact_steps = 0;
    let off = sinew::cpu::frame(&plain, &input, None)
        .expect("CPU frame, terms off")
        .positions;
    let largest = on
        .iter()
        .zip(&off)
        .map(|(a, b)| Vec3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2]).length())
        .fold(0.0f32, f32::max);
    assert!(largest > 0.0, "the fitted fox has a volume term");
    let printed = err
        .lines()
        .find_map(|l| l.split("the largest: ").nth(1))
        .and_then(|s| s.split(',').next())
        .and_then(|s| s.parse::<f32>().ok())
        .unwrap_or_else(|| panic!("no largest correction printed:\n{err}"));
    assert!(
        (printed / largest - 1.0).abs() < 1e-3,
        "printed {printed}, recomputed {largest}"
    );
    let heat = image::open(pictures.join(sinew::app::compare::CORRECTION_PICTURE))
        .unwrap()
        .to_rgba8();
    assert_eq!((heat.width(), heat.height()), (w, 480));
    let (hot, cold) = heat.pixels().fold((0, 0), |(h, c), p| {
        let [r, g, b, _] = p.0;
        (
            h + (r as u32 > b as u32 + 40 && r > g) as usize,
            c + (b as u32 > r as u32 + 20) as usize,
        )
    });
    println!("correction picture: {hot} red pixels, {cold} blue");
    assert!(hot > 50 && cold > 1000, "{hot} red, {cold} blue");

    // Again without --force: refused before any work, naming the file; nothing changed.
    let before = std::fs::read(&report).unwrap();
    assert_fails(&sinew(&args), 2, report.to_str().unwrap());
    assert_eq!(std::fs::read(&report).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sinew_compare_names_bad_inputs() {
    sinew::require_assets!();
    let dir = temp_dir("bad");
    let missing = dir.join("nothing.glb");
    let fox = fox();
    let fox = fox.to_str().unwrap();
    assert_fails(
        &sinew(&["compare", missing.to_str().unwrap(), "--clip", "Run"]),
        2,
        "nothing.glb: no such file",
    );
    let o = sinew(&["compare", fox, "--clip", "Gallop", "--backend", "cpu"]);
    assert_fails(&o, 2, "no clip named \"Gallop\"");
    assert_fails(&o, 2, "Fox.glb");
    assert_fails(&o, 2, "Survey, Walk, Run");
    assert_fails(
        &sinew(&["compare", fox, "--clip", "Run", "--frames", "0"]),
        2,
        "--frames: must be at least 1",
    );
    // A file that is no glTF.
    let junk = dir.join("junk.gltf");
    std::fs::write(&junk, "not json").unwrap();
    assert_fails(
        &sinew(&["compare", junk.to_str().unwrap(), "--clip", "Run"]),
        2,
        "junk.gltf",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
