//! Animation clips: each glTF animation's channels on the joint hierarchy, as sampled keys.
//!
//! A glTF animation is a set of *channels*, each driving one property (translation, rotation,
//! scale or morph weights) of one node from a *sampler*: an input accessor of increasing key
//! times and an output accessor of values, one per key (three for CUBICSPLINE: in-tangent,
//! value, out-tangent). Channels on nodes outside the hierarchy cannot move the skin and are
//! dropped; morph-weight channels are skipped with a warning. Keys are checked (times strictly
//! increasing and finite, values finite and as many as the interpolation needs) and rotation
//! keys normalised, then handed to [`crate::import::clip`] for sampling.

use std::collections::HashMap;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::animation::util::{ReadOutputs, Reader};
use glam::{Vec3, Vec4};

use super::super::clip::{Channel, ChannelTarget, Clip, Interpolation};
use super::accessors::{check_accessor, unreadable};
use crate::error::{Error, Result};

/// Every animation of the file as a clip over the hierarchy's joints (`node_to_joint`: file
/// node index to hierarchy index).
pub(super) fn read_clips<'s>(
    doc: &::gltf::Document,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    node_to_joint: &HashMap<usize, usize>,
    file: &str,
    warnings: &mut Vec<String>,
) -> Result<Vec<Clip>> {
    let mut clips: Vec<Clip> = Vec::new();
    let mut ignored_nodes = 0;
    for anim in doc.animations() {
        let a = anim.index();
        let name = clip_name(&anim, &clips, warnings);
        let mut channels = Vec::new();
        for ch in anim.channels() {
            let Some(target) = channel_target(&ch, a, &name, warnings) else {
                continue;
            };
            let Some(&joint) = node_to_joint.get(&ch.target().node().index()) else {
                // Not a joint nor an ancestor of one: it cannot move the skin.
                ignored_nodes += 1;
                continue;
            };
            channels.push(read_channel(&ch, target, joint, get, a, file)?);
        }
        clips.push(assemble_clip(name, channels));
    }
    if ignored_nodes > 0 {
        warnings.push(format!(
            "{ignored_nodes} animation channels target nodes that do not move the skin; ignored"
        ));
    }
    Ok(clips)
}

/// The animation's name (`animation<a>` when unnamed), `#<a>` appended when an earlier clip
/// has it (warned).
fn clip_name(anim: &::gltf::Animation, clips: &[Clip], warnings: &mut Vec<String>) -> String {
    let a = anim.index();
    let mut name = anim
        .name()
        .map(str::to_string)
        .unwrap_or_else(|| format!("animation{a}"));
    if clips.iter().any(|c| c.name == name) {
        warnings.push(format!(
            "animations[{a}] repeats the clip name \"{name}\"; renamed \"{name}#{a}\""
        ));
        name = format!("{name}#{a}");
    }
    name
}

/// The property the channel drives; `None` (warned) for morph-target weights.
fn channel_target(
    ch: &::gltf::animation::Channel,
    a: usize,
    name: &str,
    warnings: &mut Vec<String>,
) -> Option<ChannelTarget> {
    match ch.target().property() {
        ::gltf::animation::Property::Translation => Some(ChannelTarget::Translation),
        ::gltf::animation::Property::Rotation => Some(ChannelTarget::Rotation),
        ::gltf::animation::Property::Scale => Some(ChannelTarget::Scale),
        ::gltf::animation::Property::MorphTargetWeights => {
            warnings.push(format!(
                "animations[{a}] (\"{name}\"): morph-target weight channel ignored"
            ));
            None
        }
    }
}

/// Channel `ch` of animation `a`, driving `target` of hierarchy joint `joint`: its sampler's
/// interpolation, key times and values, checked.
fn read_channel<'s>(
    ch: &::gltf::animation::Channel,
    target: ChannelTarget,
    joint: usize,
    get: &(impl Fn(::gltf::Buffer) -> Option<&'s [u8]> + Clone),
    a: usize,
    file: &str,
) -> Result<Channel> {
    let sampler = ch.sampler();
    let sloc = format!("{file}: animations[{a}].samplers[{}]", sampler.index());
    let interpolation = match sampler.interpolation() {
        ::gltf::animation::Interpolation::Linear => Interpolation::Linear,
        ::gltf::animation::Interpolation::Step => Interpolation::Step,
        ::gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
    };
    let (input, output) = (sampler.input(), sampler.output());
    check_sampler_accessors(&input, &output, target, &sloc)?;

    let reader = ch.reader(get.clone());
    let times = read_key_times(&reader, &input, &sloc)?;
    let values = read_key_values(&reader, &output, target, interpolation, times.len(), &sloc)?;
    Ok(Channel {
        joint,
        target,
        interpolation,
        times,
        values,
    })
}

/// Checks the sampler's input (scalar times) and output (vectors for `target`) accessors.
fn check_sampler_accessors(
    input: &::gltf::Accessor,
    output: &::gltf::Accessor,
    target: ChannelTarget,
    sloc: &str,
) -> Result<()> {
    check_accessor(
        input,
        &[Dimensions::Scalar],
        &[DataType::F32],
        &format!("{sloc}.input"),
    )?;
    let (dims, types): (Dimensions, &[DataType]) = match target {
        ChannelTarget::Rotation => (
            Dimensions::Vec4,
            &[
                DataType::F32,
                DataType::I8,
                DataType::U8,
                DataType::I16,
                DataType::U16,
            ],
        ),
        _ => (Dimensions::Vec3, &[DataType::F32]),
    };
    check_accessor(output, &[dims], types, &format!("{sloc}.output"))
}

/// The sampler's key times, strictly increasing and finite.
fn read_key_times<'a, 's, F>(
    reader: &Reader<'a, 's, F>,
    input: &::gltf::Accessor,
    sloc: &str,
) -> Result<Vec<f32>>
where
    F: Clone + Fn(::gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let times: Vec<f32> = reader
        .read_inputs()
        .ok_or_else(|| unreadable(&format!("{sloc}.input"), input))?
        .collect();
    if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::input(
            format!("{sloc}.input"),
            format!(
                "key times must increase: key {} is {} after {}",
                k + 1,
                times[k + 1],
                times[k]
            ),
        ));
    }
    if let Some(t) = times.iter().find(|t| !t.is_finite()) {
        return Err(Error::input(
            format!("{sloc}.input"),
            format!("key time {t} is not finite"),
        ));
    }
    Ok(times)
}

/// The sampler's output values as `Vec4`s (`w` 0 for translations and scales), as many as
/// `count` keys of `target` need under `interpolation`, and finite; non-spline rotations
/// normalised.
fn read_key_values<'a, 's, F>(
    reader: &Reader<'a, 's, F>,
    output: &::gltf::Accessor,
    target: ChannelTarget,
    interpolation: Interpolation,
    count: usize,
    sloc: &str,
) -> Result<Vec<Vec4>>
where
    F: Clone + Fn(::gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let outputs = reader
        .read_outputs()
        .ok_or_else(|| unreadable(&format!("{sloc}.output"), output))?;
    let values: Vec<Vec4> = match outputs {
        ReadOutputs::Translations(it) | ReadOutputs::Scales(it) => {
            it.map(|v| Vec3::from(v).extend(0.0)).collect()
        }
        ReadOutputs::Rotations(r) => r.into_f32().map(Vec4::from).collect(),
        ReadOutputs::MorphTargetWeights(_) => unreachable!("skipped above"),
    };
    let per_key = if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    if values.len() != per_key * count {
        return Err(Error::input(
            sloc,
            format!(
                "{} output values for {} keys; {:?} needs {}",
                values.len(),
                count,
                interpolation,
                per_key * count
            ),
        ));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err(Error::input(
            format!("{sloc}.output"),
            "holds a non-finite value",
        ));
    }
    let values = if target == ChannelTarget::Rotation && interpolation != Interpolation::CubicSpline
    {
        // Keys may be stored slightly off unit length; the spline's tangents are not unit.
        values
            .into_iter()
            .map(|q| {
                if q.length() > 0.0 {
                    q.normalize()
                } else {
                    Vec4::W
                }
            })
            .collect()
    } else {
        values
    };
    Ok(values)
}

/// The clip of `channels`, spanning their earliest first key (0 when none) to their latest
/// last key.
fn assemble_clip(name: String, channels: Vec<Channel>) -> Clip {
    let start = channels
        .iter()
        .map(|c| c.times[0])
        .fold(f32::INFINITY, f32::min);
    let end = channels
        .iter()
        .map(|c| *c.times.last().expect("non-empty"))
        .fold(0.0f32, f32::max);
    Clip {
        name,
        channels,
        start: if start.is_finite() { start } else { 0.0 },
        end,
    }
}
