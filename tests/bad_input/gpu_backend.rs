//! The GPU backend policy: no adapter (`--backend gpu` fails, `auto` falls back to the CPU), a
//! device lost mid-run, and no Wayland probe noise on stderr without a Wayland session.

use std::process::Command;

use serde_json::{json, Value};
use sinew::Error;

use crate::support::{assert_fails, data_dir, example_rig, p, sinew, stderr, stdout, temp_dir};

/// `--backend gpu` without the adapter asked for fails at run time (exit 1) saying how to get
/// one, and writes nothing; `--backend auto` falls back to the CPU, says so, and says which
/// backend made the frames in the report.
#[test]
fn no_adapter_gpu_fails_and_auto_falls_back() {
    let rig = example_rig("no-adapter", |_| {});
    let out = rig.with_file_name("out");
    let env = [("WGPU_ADAPTER_NAME", "no-such-adapter")];
    let o = sinew(
        &[
            "deform",
            p(&rig),
            "--out",
            p(&out),
            "--frames",
            "0..2",
            "--backend",
            "gpu",
        ],
        &env,
    );
    assert_fails(&o, 1, "GPU: no adapter named like \"no-such-adapter\"");
    assert!(stderr(&o).contains("--backend cpu"), "{}", stderr(&o));
    assert!(!out.join("report.json").exists() && !out.join("frames").exists());

    let o = sinew(
        &[
            "deform",
            p(&rig),
            "--out",
            p(&out),
            "--frames",
            "0..2",
            "--backend",
            "auto",
        ],
        &env,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("no GPU adapter") && err.contains("using the CPU reference"),
        "{err}"
    );
    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["backend"], json!("cpu"), "{report}");
    assert_eq!(report["frames"].as_array().unwrap().len(), 2);
}

/// A device lost between frames: the next frame and the read-back are errors, not panics.
#[test]
fn device_lost_mid_run_is_an_error() {
    use sinew::gpu::{Engine, GpuContext};
    let rig = sinew::rig::load_rig(&data_dir().join("example.json")).unwrap();
    let rig_skin = rig.skin();
    let rig_options = rig.build_options(&rig_skin);
    let (model, _) =
        sinew::anchor::build_model(rig.body.clone(), rig_skin, rig.params.clone(), rig_options)
            .unwrap();
    let ctx = GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    eprintln!("adapter: {}", ctx.summary());
    let mut engine = Engine::new(&ctx, &model).unwrap();
    let input = model.frame_input(&rig.animation.sample_frame(model.body.skeleton.len(), 3));
    engine.frame(&input).unwrap();
    let before = engine.read_back().unwrap();
    assert_eq!(before.positions.len(), model.vertex_count());

    ctx.device.destroy();
    // The engine learns of the loss through the device-lost callback and refuses the frame.
    let after = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| engine.frame(&input)));
    match after {
        Ok(Err(e)) => {
            let text = e.to_string();
            eprintln!("after device.destroy(): {text}");
            assert!(matches!(e, Error::Gpu(_)), "{e:?}");
            assert_eq!(e.exit_code(), 1);
            assert!(
                text.contains("device was lost") && text.contains("--backend cpu"),
                "{text}"
            );
        }
        Ok(Ok(())) => panic!("a frame on a destroyed device succeeded"),
        Err(panic) => panic!(
            "a frame on a destroyed device panicked: {}",
            panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        ),
    }
}

/// No command prints Mesa's device-select probe for a Wayland display
/// ("XDG_RUNTIME_DIR is invalid or not set") where there is no Wayland session, while the
/// adapter is still found (`sinew info` lists the llvmpipe adapter the environment pins).
#[test]
fn no_wayland_probe_noise_without_a_wayland_session() {
    let dir = temp_dir("xdg-noise");
    let run = |args: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_sinew"));
        c.args(args)
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("NODEVICE_SELECT")
            .env_remove("MESA_VK_DEVICE_SELECT")
            .env_remove("XDG_RUNTIME_DIR");
        c.output().expect("the sinew binary runs")
    };
    let info = run(&["info"]);
    assert_eq!(info.status.code(), Some(0), "{}", stderr(&info));
    assert!(stdout(&info).contains("adapters ("), "{}", stdout(&info));
    let name = std::env::var("WGPU_ADAPTER_NAME").unwrap_or_default();
    assert!(
        stdout(&info).to_lowercase().contains(&name.to_lowercase()),
        "the adapter {name:?} is still listed:\n{}",
        stdout(&info)
    );
    let rig = example_rig("xdg-noise-rig", |_| {});
    let out = dir.join("frames");
    let deform = run(&["deform", p(&rig), "--out", p(&out), "--backend", "gpu"]);
    assert_eq!(deform.status.code(), Some(0), "{}", stderr(&deform));
    for o in [&info, &deform] {
        assert!(
            !stderr(o).contains("XDG_RUNTIME_DIR") && !stdout(o).contains("XDG_RUNTIME_DIR"),
            "backend noise:\n{}",
            stderr(o)
        );
    }
}
