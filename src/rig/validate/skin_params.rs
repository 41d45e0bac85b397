//! The skin parameters (`skin_params`), group by group in the order they are documented:
//! relaxation, seams, volume, the blend toward LBS, contact, and pass counts. Each error names
//! the parameter, its value and the range it must be in, with what that range means.
//!
//! Every check is one [`Rule`] in the table of its group, checked in the table's order; the
//! first one broken is the error.

use super::{Locator, MAX_MAGNITUDE};
use crate::error::Result;
use crate::model::SkinParams;

/// One check of one skin parameter: whether it holds, and the error's words when not
/// (`skin_params.NAME: VALUE; MUST`).
struct Rule {
    name: &'static str,
    holds: bool,
    value: String,
    must: String,
}

impl Rule {
    /// `name` with value `value` must satisfy `holds`, or the error says `must`.
    fn new(name: &'static str, value: impl std::fmt::Display, holds: bool, must: &str) -> Rule {
        Rule {
            name,
            holds,
            value: value.to_string(),
            must: must.to_string(),
        }
    }
}

/// A finite number `>= 0`.
fn non_negative(x: f32) -> bool {
    x.is_finite() && x >= 0.0
}

/// In `(0, 1]`.
fn fraction(x: f32) -> bool {
    x > 0.0 && x <= 1.0
}

/// The skin parameters, group by group in the order they are documented.
pub(super) fn check_skin_params(p: &SkinParams, at: &Locator) -> Result<()> {
    let groups = [
        relaxation_rules(p),
        seam_rules(p),
        volume_rules(p),
        blend_rules(p),
        contact_rules(p),
        pass_count_rules(p),
    ];
    match groups.iter().flatten().find(|r| !r.holds) {
        Some(r) => Err(at.err(
            format!("skin_params.{}", r.name),
            format!("{}; {}", r.value, r.must),
        )),
        None => Ok(()),
    }
}

/// Relaxation: the anchor and edge stiffnesses, compression ratio and prestretch.
fn relaxation_rules(p: &SkinParams) -> Vec<Rule> {
    let mut rules = vec![
        Rule::new(
            "anchor_stiffness",
            p.anchor_stiffness,
            p.anchor_stiffness.is_finite() && p.anchor_stiffness > 0.0,
            "it must be positive (it holds every vertex to its anchor)",
        ),
        Rule::new(
            "edge_stiffness",
            p.edge_stiffness,
            non_negative(p.edge_stiffness),
            "it must be 0 or positive",
        ),
    ];
    // Relaxation sums stiffness x position over a vertex's springs in f32.
    for (name, k) in [
        ("anchor_stiffness", p.anchor_stiffness),
        ("edge_stiffness", p.edge_stiffness),
    ] {
        rules.push(Rule::new(
            name,
            format!("{k:e}"),
            k <= MAX_MAGNITUDE,
            &format!("stiffnesses must be at most {MAX_MAGNITUDE:e} (only their ratio matters)"),
        ));
    }
    rules.extend([
        Rule::new(
            "compress_ratio",
            p.compress_ratio,
            (0.0..=1.0).contains(&p.compress_ratio),
            "it must be in [0, 1] (the stiffness of a compressed spring relative to a stretched one)",
        ),
        Rule::new(
            "prestretch",
            p.prestretch,
            p.prestretch >= 0.0 && p.prestretch < 1.0,
            "it must be in [0, 1) (springs rest at (1 - prestretch) times their rest length)",
        ),
    ]);
    rules
}

/// Seams and bands: the seam and blend bands and the seam stiffness.
fn seam_rules(p: &SkinParams) -> Vec<Rule> {
    let band = "it must be 0 (off) or a positive length in skin units";
    vec![
        Rule::new("seam_band", p.seam_band, non_negative(p.seam_band), band),
        Rule::new("blend_band", p.blend_band, non_negative(p.blend_band), band),
        Rule::new(
            "seam_stiffness",
            p.seam_stiffness,
            fraction(p.seam_stiffness),
            "it must be in (0, 1] (the anchor stiffness at a seam relative to elsewhere)",
        ),
    ]
}

/// Volume preservation: its stiffness, locality and clearance.
fn volume_rules(p: &SkinParams) -> Vec<Rule> {
    vec![
        Rule::new(
            "volume_stiffness",
            p.volume_stiffness,
            fraction(p.volume_stiffness),
            "it must be in (0, 1] (the fraction of the volume error one projection removes)",
        ),
        Rule::new(
            "volume_locality",
            p.volume_locality,
            non_negative(p.volume_locality),
            "it must be a finite distance >= 0 (skin units; 0 spreads the volume correction over the whole skin)",
        ),
        Rule::new(
            "volume_clearance",
            p.volume_clearance,
            non_negative(p.volume_clearance),
            "it must be a finite distance >= 0 (skin units; 0 turns the clearance off)",
        ),
    ]
}

/// The blend toward linear blend skinning: its amount and gap.
fn blend_rules(p: &SkinParams) -> Vec<Rule> {
    vec![
        Rule::new(
            "lbs_blend",
            p.lbs_blend,
            non_negative(p.lbs_blend),
            "it must be a finite number >= 0 (0 off; 1 blends skin shared half and half between two joints halfway toward LBS)",
        ),
        Rule::new(
            "lbs_blend_gap",
            p.lbs_blend_gap,
            non_negative(p.lbs_blend_gap),
            "it must be a finite distance >= 0 (skin units; 0 turns it off)",
        ),
    ]
}

/// Contact: its thickness, stiffness and number of steps.
fn contact_rules(p: &SkinParams) -> Vec<Rule> {
    let max_steps = crate::cpu::contact::MAX_STEPS;
    vec![
        Rule::new(
            "contact_thickness",
            p.contact_thickness,
            non_negative(p.contact_thickness),
            "it must be a finite distance >= 0 (skin units; 0 turns contact off)",
        ),
        Rule::new(
            "contact_stiffness",
            p.contact_stiffness,
            fraction(p.contact_stiffness),
            "it must be in (0, 1] (the fraction of a penetration one contact step removes)",
        ),
        Rule::new(
            "contact_steps",
            p.contact_steps,
            p.contact_steps <= max_steps,
            &format!("at most {max_steps} (each is nine GPU passes; 0 turns contact off)"),
        ),
    ]
}

/// Pass counts and convergence: volume projections, iterations, check interval and tolerance.
fn pass_count_rules(p: &SkinParams) -> Vec<Rule> {
    let max_projections = crate::cpu::volume::MAX_PROJECTIONS;
    vec![
        Rule::new(
            "volume_projections",
            p.volume_projections,
            p.volume_projections <= max_projections,
            &format!("use 0 (off) to {max_projections} (each projection is three GPU passes; 2 or 3 restore the volume to rounding)"),
        ),
        Rule::new(
            "iterations",
            p.iterations,
            p.iterations > 0,
            "relaxation needs at least 1 iteration",
        ),
        Rule::new(
            "check_every",
            p.check_every,
            p.check_every > 0,
            "the convergence check runs every N iterations, N >= 1",
        ),
        Rule::new(
            "tolerance",
            p.tolerance,
            non_negative(p.tolerance),
            "it must be 0 or positive",
        ),
    ]
}
