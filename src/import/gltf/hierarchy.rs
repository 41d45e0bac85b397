//! The joint hierarchy: the skin's joints and every ancestor, parents first.
//!
//! glTF nodes form a forest: each node lists its children and has at most one parent. A skin
//! names its joints, which need not be one connected chain (IK controllers, an armature node
//! that is not itself a joint), so the hierarchy kept is the joints plus all their ancestors,
//! walked depth-first from the roots (the default scene's first, in its order) with children in
//! file order, so that parents come before children. Each node keeps its own local transform
//! as its rest pose, decomposed into translation, rotation and scale.

use std::collections::HashMap;

use glam::{DAffine3, Quat, Vec3};

use super::super::clip::LocalTrs;
use super::{GltfAsset, JointNode};
use crate::error::{Error, Result};

/// World transform of every node of a parents-first hierarchy for the given local transforms:
/// `global(i) = global(parent(i)) * local(i)`, chained in f64 (rounded once by the caller).
pub fn global_transforms(joints: &[JointNode], locals: &[LocalTrs]) -> Vec<DAffine3> {
    let mut out: Vec<DAffine3> = Vec::with_capacity(joints.len());
    for (j, l) in joints.iter().zip(locals) {
        out.push(chained(j.parent, l.to_daffine(), &out));
    }
    out
}

impl GltfAsset {
    /// World transform of every node at the bind pose: a skin joint's is its inverse bind
    /// matrix inverted; any other node's follows from its parent and its rest transform.
    pub fn bind_globals(&self) -> Vec<DAffine3> {
        let mut out: Vec<DAffine3> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            out.push(match j.skin_joint {
                Some(k) => self.inverse_bind[k].as_daffine3().inverse(),
                None => chained(j.parent, j.rest.to_daffine(), &out),
            });
        }
        out
    }
}

/// One step of the parent chain: `global(parent) * local`, or `local` at a root. `done` holds
/// the globals of the nodes before this one (parents come first).
fn chained(parent: Option<usize>, local: DAffine3, done: &[DAffine3]) -> DAffine3 {
    match parent {
        Some(p) => done[p] * local,
        None => local,
    }
}

/// The skin's joints and all their ancestors, parents first.
pub(super) fn build_hierarchy(
    doc: &::gltf::Document,
    skin_nodes: &[usize],
    file: &str,
    warnings: &mut Vec<String>,
) -> Result<Vec<JointNode>> {
    let node_count = doc.nodes().count();
    let parent = parents(doc, node_count, file)?;
    let wanted = mark_wanted(skin_nodes, &parent, node_count);
    let roots = roots(doc, &wanted, &parent);
    let (out, index_of) = walk(doc, &parent, &wanted, roots, skin_nodes, file, warnings)?;
    check_reached(&wanted, &index_of, &parent, file)?;
    Ok(out)
}

/// Every node's parent, an error where a node is the child of two.
fn parents(doc: &::gltf::Document, node_count: usize, file: &str) -> Result<Vec<Option<usize>>> {
    let mut parent: Vec<Option<usize>> = vec![None; node_count];
    for n in doc.nodes() {
        for c in n.children() {
            if let Some(p) = parent[c.index()] {
                return Err(Error::input(
                    format!("{file}: nodes[{}]", c.index()),
                    format!("is a child of both nodes[{p}] and nodes[{}]; a node has at most one parent", n.index()),
                ));
            }
            parent[c.index()] = Some(n.index());
        }
    }
    Ok(parent)
}

/// Marks the joints and their ancestors.
fn mark_wanted(skin_nodes: &[usize], parent: &[Option<usize>], node_count: usize) -> Vec<bool> {
    let mut wanted = vec![false; node_count];
    for &j in skin_nodes {
        let mut n = Some(j);
        while let Some(i) = n.filter(|&i| !wanted[i]) {
            wanted[i] = true;
            n = parent[i];
        }
    }
    wanted
}

/// Roots: those of the default scene first, in its order, then any other, by index.
fn roots(doc: &::gltf::Document, wanted: &[bool], parent: &[Option<usize>]) -> Vec<usize> {
    let mut roots: Vec<usize> = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .map(|s| {
            s.nodes()
                .map(|n| n.index())
                .filter(|&i| wanted[i] && parent[i].is_none())
                .collect()
        })
        .unwrap_or_default();
    for i in 0..wanted.len() {
        if wanted[i] && parent[i].is_none() && !roots.contains(&i) {
            roots.push(i);
        }
    }
    roots
}

/// Depth-first from `roots` over the marked nodes, children in file order (for a typical
/// armature this is the skin's own order): the hierarchy, and each node's index in it.
fn walk(
    doc: &::gltf::Document,
    parent: &[Option<usize>],
    wanted: &[bool],
    roots: Vec<usize>,
    skin_nodes: &[usize],
    file: &str,
    warnings: &mut Vec<String>,
) -> Result<(Vec<JointNode>, HashMap<usize, usize>)> {
    let nodes: Vec<::gltf::Node> = doc.nodes().collect();
    let skin_index: HashMap<usize, usize> = skin_nodes
        .iter()
        .enumerate()
        .map(|(k, &n)| (n, k))
        .collect();
    let mut out: Vec<JointNode> = Vec::new();
    let mut index_of: HashMap<usize, usize> = HashMap::new();
    let mut names: HashMap<String, usize> = HashMap::new();
    let mut stack: Vec<usize> = roots.into_iter().rev().collect();
    while let Some(i) = stack.pop() {
        let node = &nodes[i];
        let rest = rest_transform(node, i, file, warnings)?;
        let name = unique_name(node, i, &mut names, &out, warnings);
        index_of.insert(i, out.len());
        out.push(JointNode {
            name,
            node: i,
            parent: parent[i].map(|p| index_of[&p]),
            rest,
            skin_joint: skin_index.get(&i).copied(),
        });
        let kids: Vec<usize> = node
            .children()
            .map(|c| c.index())
            .filter(|&c| wanted[c])
            .collect();
        stack.extend(kids.into_iter().rev());
    }
    Ok((out, index_of))
}

/// Node `i`'s local transform as translation, unit rotation and scale, all finite (a matrix
/// is decomposed, with a warning).
fn rest_transform(
    node: &::gltf::Node,
    i: usize,
    file: &str,
    warnings: &mut Vec<String>,
) -> Result<LocalTrs> {
    let (t, r, s) = node.transform().decomposed();
    let rotation = Quat::from_array(r);
    let rest = LocalTrs {
        translation: Vec3::from(t),
        rotation: if rotation.length_squared() > 0.0 {
            rotation.normalize()
        } else {
            Quat::IDENTITY
        },
        scale: Vec3::from(s),
    };
    if !(rest.translation.is_finite() && rest.rotation.is_finite() && rest.scale.is_finite()) {
        return Err(Error::input(
            format!("{file}: nodes[{i}]"),
            "has a non-finite transform",
        ));
    }
    if matches!(node.transform(), ::gltf::scene::Transform::Matrix { .. }) {
        warnings.push(format!(
            "nodes[{i}]: transform given as a matrix, decomposed into TRS"
        ));
    }
    Ok(rest)
}

/// Node `i`'s name (`node<i>` when unnamed), `#<i>` appended when an earlier node of `out`
/// has it (warned); recorded in `names` as the next index of `out`.
fn unique_name(
    node: &::gltf::Node,
    i: usize,
    names: &mut HashMap<String, usize>,
    out: &[JointNode],
    warnings: &mut Vec<String>,
) -> String {
    let mut name = node
        .name()
        .map(str::to_string)
        .unwrap_or_else(|| format!("node{i}"));
    if let Some(&other) = names.get(&name) {
        warnings.push(format!(
            "nodes[{i}] repeats the name \"{name}\" of nodes[{}]; renamed \"{name}#{i}\"",
            out[other].node
        ));
        name = format!("{name}#{i}");
    }
    names.insert(name.clone(), out.len());
    name
}

/// A marked node the walk from the roots never reached hangs in a cycle of parents (one
/// parent each, so no root above it): an error naming a node on the cycle.
fn check_reached(
    wanted: &[bool],
    index_of: &HashMap<usize, usize>,
    parent: &[Option<usize>],
    file: &str,
) -> Result<()> {
    let node_count = wanted.len();
    if let Some(mut i) = (0..node_count).find(|&i| wanted[i] && !index_of.contains_key(&i)) {
        // Climb until a node repeats: that one is on the cycle.
        let mut seen = vec![false; node_count];
        while !seen[i] {
            seen[i] = true;
            i = parent[i].expect("an unreached node has a parent");
        }
        return Err(Error::input(
            format!("{file}: nodes[{i}]"),
            "is its own ancestor (the node graph has a cycle)",
        ));
    }
    Ok(())
}
