//! Renders one frame of a scene's emulated camera to a JPEG file.
//!
//! `cargo run --example camera_frame -- SCENE.toml T_S OUT.jpg|OUT.ppm [WIDTH HEIGHT]`

use std::sync::Arc;

use anyhow::Context as _;
use roadscan::sim::camera::{CameraRig, CameraSpec};
use roadscan::sim::{Scene, SimSettings, WorldModel};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, t, out, rest @ ..] = args.as_slice() else {
        anyhow::bail!("usage: camera_frame SCENE.toml T_S OUT.jpg [WIDTH HEIGHT]");
    };
    let scene = Scene::load(scene.as_ref())?;
    let mut spec = scene.camera.clone().unwrap_or_default();
    if let [w, h] = rest {
        let (w, h): (u32, u32) = (w.parse()?, h.parse()?);
        let k = f64::from(w) / f64::from(spec.width_px);
        spec = CameraSpec {
            width_px: w,
            height_px: h,
            fx_px: spec.fx_px * k,
            fy_px: spec.fy_px * k,
            cx_px: None,
            cy_px: None,
            ..spec
        };
    }
    let model = Arc::new(WorldModel::new(scene, &SimSettings::default(), 1)?);
    let rig = CameraRig::new(model, spec);
    let started = std::time::Instant::now();
    let t_s: f64 = t.parse().context("T_S")?;
    let bytes = if out.ends_with(".ppm") {
        // Binary PPM (netpbm P6): for viewers without JPEG.
        let s = rig.spec();
        let mut b = format!("P6\n{} {}\n255\n", s.width_px, s.height_px).into_bytes();
        b.extend(rig.frame_rgb(t_s)?);
        b
    } else {
        rig.frame_jpeg(t_s)?
    };
    eprintln!(
        "{} bytes in {:.3} s",
        bytes.len(),
        started.elapsed().as_secs_f64()
    );
    std::fs::write(out, bytes)?;
    Ok(())
}
