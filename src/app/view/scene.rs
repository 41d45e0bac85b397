//! What `sinew view` plays: a model, the poses of its clip frame by frame, and, for a glTF
//! input, the two baselines on the same skin.
//!
//! A rig file plays its own animation (`frame_count` frames at its `fps`). A glTF is fitted
//! on the fly as `sinew compare` fits it ([`crate::compare::fit_model`], `--clip` or the
//! file's first clip) and plays that clip at [`GLTF_FPS`], frame `k` of `N` at `t = k / N × T`
//! so that the loop closes; LBS and DQS ([`crate::import::lbs`], [`crate::import::dqs`]) skin
//! the same welded vertices at the same `t`. A rig has no glTF skin weights to blend, so its
//! baselines are unavailable, and [`Scene::baselines`] says why.

use std::path::Path;

use glam::{Affine3A, Vec3};

use crate::animation::Animation;
use crate::error::{Error, Result};
use crate::import::gltf::GltfAsset;
use crate::import::Attachment;
use crate::layout::SliceFrame;
use crate::model::{FrameInput, Model};
use crate::output::attachments as attached;
use crate::render::{vertex_normals, AnatomyMeshes, Camera};

/// Frames per second a glTF clip is played at (its keys are interpolated in between).
pub const GLTF_FPS: f32 = 30.0;

/// Where the frames come from.
enum Source {
    Rig {
        animation: Animation,
        attachments: Vec<Attachment>,
    },
    Gltf {
        asset: Box<GltfAsset>,
        clip: String,
        duration: f32,
    },
}

/// A skin drawn from the host: `vec4` positions and normals, welded order.
pub struct HostSkin {
    /// One position per welded skin vertex, world units, w = 1.
    pub positions: Vec<[f32; 4]>,
    /// Area-weighted vertex normals of those positions (`render::vertex_normals`), w = 0.
    pub normals: Vec<[f32; 4]>,
}

/// What the window plays: the model built from the input, and where its frames' poses come from.
pub struct Scene {
    /// The input, as given, and its clip: the window's title.
    pub title: String,
    /// The anchored model the engine deforms: the rig's, or the glTF fitted on load.
    pub model: Model,
    source: Source,
    /// Frames in one loop: the rig animation's `frame_count`, or a glTF clip's duration x fps.
    pub frames: usize,
    /// Frames per second the clip plays at: the rig animation's, or [`GLTF_FPS`].
    pub fps: f32,
}

/// A glTF by its extension; anything else is read as a rig file.
fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

impl Scene {
    /// Loads `path` (a rig file or a rigged glTF/GLB) and builds its model. A missing or
    /// unreadable file is `Error::Read`, naming it.
    pub fn load(path: &Path, clip: Option<&str>) -> Result<Scene> {
        check_readable(path)?;
        check_clip(path, clip)?;
        if is_gltf(path) {
            Scene::load_gltf(path, clip)
        } else {
            Scene::load_rig(path)
        }
    }

    fn load_rig(path: &Path) -> Result<Scene> {
        let rig = crate::rig::load_rig(path)?;
        let skin = rig.skin();
        crate::app::commands::print_warnings(path, &rig, &skin);
        let options = rig.build_options(&skin);
        let (model, _) =
            crate::anchor::build_model(rig.body.clone(), skin, rig.params.clone(), options)?;
        let frames = rig.animation.frame_count();
        Ok(Scene {
            title: path.display().to_string(),
            model,
            fps: rig.animation.fps,
            frames,
            source: Source::Rig {
                animation: rig.animation,
                attachments: rig.attachments,
            },
        })
    }

    fn load_gltf(path: &Path, clip: Option<&str>) -> Result<Scene> {
        let clip = match clip {
            Some(c) => c.to_string(),
            None => {
                let asset = crate::import::load_gltf(path)?;
                asset
                    .clip_names()
                    .first()
                    .map(|c| c.to_string())
                    .ok_or_else(|| {
                        Error::input(
                            path.display().to_string(),
                            "has no animation clips to play; give a rigged glTF with a clip",
                        )
                    })?
            }
        };
        let fitted = crate::compare::fit_model(path, &clip)?;
        eprint!("{}", fitted.fit.summary());
        let duration = fitted.asset.clip_duration(&clip)?;
        let frames = ((duration as f64 * GLTF_FPS as f64).round() as usize).max(1);
        Ok(Scene {
            title: format!("{} ({clip})", path.display()),
            model: fitted.model,
            fps: GLTF_FPS,
            frames,
            source: Source::Gltf {
                asset: Box::new(fitted.asset),
                clip,
                duration,
            },
        })
    }

    /// The clip time of frame `k` (wrapped into the clip).
    pub fn time_of(&self, k: usize) -> f32 {
        let k = k % self.frames.max(1);
        match &self.source {
            Source::Rig { animation, .. } => animation.frame_time(k),
            Source::Gltf { duration, .. } => k as f32 / self.frames as f32 * duration,
        }
    }

    /// The engine's input for frame `k` (FK on the CPU).
    pub fn input(&self, k: usize) -> Result<FrameInput> {
        let segments = self.model.body.skeleton.len();
        let t = self.time_of(k);
        let pose = match &self.source {
            Source::Rig { animation, .. } => animation.sample(segments, t),
            Source::Gltf { asset, clip, .. } => {
                crate::compare::pose_for(asset, &self.model, clip, t)?
            }
        };
        Ok(self.model.frame_input(&pose))
    }

    /// The anatomy in `input`'s pose (its muscles' slice frames computed on the CPU, as the
    /// pictures of `deform --render` do).
    pub fn anatomy(&self, input: &FrameInput) -> Result<AnatomyMeshes> {
        let model = &self.model;
        let mut frames = vec![SliceFrame::default(); model.packed.slices.len()];
        crate::cpu::slice_frames(
            &input.segment_world,
            &model.packed.muscles,
            &model.packed.slices,
            &mut frames,
        );
        AnatomyMeshes::from_frame(model, input, &frames)
    }

    /// The rig's attachments (antlers, hats) in `input`'s pose, moved with their segments.
    pub fn attachments(&self, input: &FrameInput) -> AnatomyMeshes {
        let Source::Rig { attachments, .. } = &self.source else {
            return AnatomyMeshes::default();
        };
        if attachments.is_empty() {
            return AnatomyMeshes::default();
        }
        let (carried, _) = attached::carriers(attachments, &self.model.body.skeleton);
        let world: Vec<Affine3A> = input.segment_world.iter().map(|w| w.to_affine()).collect();
        attached::meshes(&carried, &attached::place_all(&carried, &world))
    }

    /// Why this input has no LBS and DQS to show beside sinew; `None` when it has them.
    pub fn baselines_unavailable(&self) -> Option<&'static str> {
        match &self.source {
            Source::Rig { .. } => {
                Some("LBS | DQS: only for a glTF input (a rig file has no skin weights to blend)")
            }
            Source::Gltf { asset, .. } if asset.positions.len() != self.model.vertex_count() => {
                Some("LBS | DQS: unavailable (the fitted skin is not the glTF's welded skin)")
            }
            Source::Gltf { .. } => None,
        }
    }

    /// LBS and DQS of frame `k` (an error where [`Scene::baselines_unavailable`] says why).
    pub fn baselines(&self, k: usize) -> Result<[HostSkin; 2]> {
        if let Some(why) = self.baselines_unavailable() {
            return Err(Error::input("view", why));
        }
        let Source::Gltf { asset, clip, .. } = &self.source else {
            return Err(Error::input("view", "LBS | DQS: no glTF"));
        };
        let t = self.time_of(k);
        let host = |p: Vec<Vec3>| {
            let p: Vec<[f32; 3]> = p.iter().map(|v| v.to_array()).collect();
            HostSkin {
                normals: vertex_normals(&p, &self.model.skin.triangles),
                positions: p.iter().map(|v| [v[0], v[1], v[2], 1.0]).collect(),
            }
        };
        Ok([
            host(crate::import::lbs::skin_clip(asset, clip, t)?),
            host(crate::import::dqs::skin_clip(asset, clip, t)?),
        ])
    }

    /// Points that every frame of the clip stays inside ([`crate::app::pictures::clip_points`]):
    /// the camera framed on them holds the whole clip.
    pub fn framing_points(&self) -> Result<Vec<Vec3>> {
        match &self.source {
            Source::Rig {
                animation,
                attachments,
            } => {
                let (carried, _) = attached::carriers(attachments, &self.model.body.skeleton);
                Ok(crate::app::pictures::clip_points(
                    &self.model,
                    animation,
                    0..self.frames,
                    &carried,
                ))
            }
            Source::Gltf { asset, clip, .. } => {
                let poses = (0..self.frames)
                    .map(|k| crate::compare::pose_for(asset, &self.model, clip, self.time_of(k)))
                    .collect::<Result<Vec<_>>>()?;
                Ok(crate::app::pictures::clip_points_of(
                    &self.model,
                    poses,
                    &[],
                ))
            }
        }
    }

    /// The camera that frames [`Scene::framing_points`] in a picture of `aspect`.
    pub fn home_camera(points: &[Vec3], aspect: f32) -> Camera {
        Camera::framing_points(points, Camera::THREE_QUARTER, aspect)
    }
}

/// `--clip` picks a glTF's clip; a rig file plays its own animation.
pub fn check_clip(path: &Path, clip: Option<&str>) -> Result<()> {
    if clip.is_some() && !is_gltf(path) {
        return Err(Error::input(
            "--clip",
            format!(
                "{} is a rig file, which plays its own animation; --clip picks a glTF's clip",
                path.display()
            ),
        ));
    }
    Ok(())
}

/// A missing or unreadable input is bad input naming the path (exit 2), before any work.
pub fn check_readable(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    if !meta.is_file() {
        return Err(Error::input(
            path.display().to_string(),
            "is not a file (expected a rig .json, or a rigged .gltf or .glb)",
        ));
    }
    std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
    Ok(())
}
