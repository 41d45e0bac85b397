//! The nearest-component search against brute force (ties to the lower index, re-anchoring
//! to a spanned bone) and the report it writes: per-component counts, ties and far vertices.

use crate::support::{brute_distances, setup};
use glam::Vec3;
use sinew::anchor::anchor_skin;

#[test]
fn every_vertex_goes_to_the_brute_force_nearest_component() {
    let s = setup();
    let a = &s.anchoring;
    let mut clear_wins = 0;
    let mut kinds = [0usize; 3];
    for (i, &x) in s.points.iter().enumerate() {
        let d = brute_distances(&s.body, &s.rest, &s.frames, &s.packed, x);
        let (best, best_d) =
            d.iter().enumerate().fold(
                (0, f64::INFINITY),
                |b, (c, &dc)| if dc < b.1 { (c, dc) } else { b },
            );
        let chosen = a.component[i] as usize;
        // The chosen component is as near as the nearest, up to f32 rounding...
        let tol = 1e-6 * s.extent as f64;
        assert!(
            d[chosen] <= best_d + tol,
            "vertex {i} at {x}: chose {chosen} at {}, nearest is {best} at {best_d}",
            d[chosen]
        );
        assert!(
            (a.distance[i] as f64 - d[chosen]).abs() <= tol,
            "vertex {i}: reported {} vs {}",
            a.distance[i],
            d[chosen]
        );
        // ...and is the nearest outright whenever the runner-up is not within rounding.
        let runner_up = d
            .iter()
            .enumerate()
            .filter(|&(c, _)| c != best)
            .map(|(_, &dc)| dc)
            .fold(f64::INFINITY, f64::min);
        if runner_up - best_d > 10.0 * tol {
            assert_eq!(chosen, best, "vertex {i} at {x}: distances {d:?}");
            clear_wins += 1;
        }
        // Exact ties (several solids holding the vertex): the lowest index.
        if best_d == 0.0 {
            assert_eq!(
                chosen,
                d.iter().position(|&dc| dc == 0.0).unwrap(),
                "vertex {i}: tie not to the lower index"
            );
        }
        // A reanchored vertex goes to the nearest rigid component on its muscle's segments.
        if let Some(r) = a.report.reanchored.iter().find(|r| r.vertex == i) {
            let m = &s.body.muscles[r.muscle - s.body.rigids.len()];
            let ends: Vec<usize> = m
                .origins
                .iter()
                .chain(&m.insertions)
                .map(|a| a.segment)
                .collect();
            let own: Vec<usize> = (0..s.body.rigids.len())
                .filter(|&c| ends.contains(&s.body.rigids[c].segment))
                .collect();
            assert!(own.contains(&r.component), "vertex {i}: {r:?}");
            let nearest_own = own.iter().map(|&c| d[c]).fold(f64::INFINITY, f64::min);
            assert!(
                d[r.component] <= nearest_own + tol,
                "vertex {i}: {r:?} {d:?}"
            );
        }
        kinds[match s.body.component_kind(chosen).as_str() {
            "bone" => 0,
            "stuffing" => 1,
            _ => 2,
        }] += 1;
    }
    assert!(clear_wins > s.points.len() * 9 / 10, "{clear_wins}");
    assert!(
        kinds.iter().all(|&k| k > 50),
        "every kind gets vertices: {kinds:?}"
    );
}

#[test]
fn report_counts_and_ties() {
    let s = setup();
    let r = &s.anchoring.report;
    assert_eq!(r.vertices, s.points.len());
    assert_eq!(
        r.components.iter().map(|c| c.vertices).sum::<usize>(),
        s.points.len()
    );
    let names: Vec<&str> = r.components.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        ["humerus", "ulna", "hand", "fat", "fat_twin", "biceps", "triceps"]
    );
    // The twin is identical to "fat" and comes later: it ties every time and never wins.
    assert!(r.components[3].vertices > 0);
    assert_eq!(r.components[4].vertices, 0);
    for (c, cr) in r.components.iter().enumerate() {
        let mine: Vec<f32> = (0..s.points.len())
            .filter(|&i| s.anchoring.component[i] as usize == c)
            .map(|i| s.anchoring.distance[i])
            .collect();
        assert_eq!(cr.vertices, mine.len());
        assert_eq!(cr.max_distance, mine.iter().copied().fold(0.0, f32::max));
    }
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    // Far: the threshold is a tenth of the extent; these points are all close to the arm.
    assert!((r.far.threshold - 0.1 * s.extent).abs() < 1e-6);
    let worst = s.anchoring.distance.iter().copied().fold(0.0, f32::max);
    assert_eq!(r.far.worst_distance, worst);
    assert_eq!(s.anchoring.distance[r.far.worst_vertex.unwrap()], worst);
    assert_eq!(
        r.far.count,
        s.anchoring
            .distance
            .iter()
            .filter(|&&d| d > r.far.threshold)
            .count()
    );
    // The JSON names kinds as the rig file does.
    let json = serde_json::to_value(r).unwrap();
    let kinds: Vec<&str> = json["components"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        ["bone", "bone", "bone", "stuffing", "stuffing", "muscle", "muscle"]
    );
}

#[test]
fn a_far_vertex_is_reported() {
    let s = setup();
    let mut points = s.points.clone();
    points.push(Vec3::new(3.0, -0.75, 0.0));
    let a = anchor_skin(&s.body, &s.packed, &s.frames, &points).unwrap();
    let far = &a.report.far;
    assert_eq!(far.worst_vertex, Some(points.len() - 1));
    assert!(far.count >= 1 && far.worst_distance > 2.5, "{far:?}");
}
