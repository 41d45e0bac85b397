//! Measurement script (issue 12): how long one contact step of the CPU reference takes on the
//! built-in creature at the resolutions given (default 20,000), the hash of the triangles
//! included (`cpu::contact`), and how many vertices it pushes, on the creature's pose at
//! t = 0.3 s after relaxation: `cargo run --release --example contact_search -- 20000 1000000`.
//! With `frames DIR...`: the most crossings beyond rest over the OBJ frames `sinew demo --out
//! DIR` wrote; with `why FILE.obj`: for each crossing of one creature frame, the rest distance
//! of the edge's vertices to the crossed triangle (in thicknesses) and their mesh hops to it.
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("frames") {
        return crossings(&args[1..]);
    }
    if args.first().map(String::as_str) == Some("why") {
        return why(&args[1]);
    }
    let sizes: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() {
        vec![20_000]
    } else {
        sizes
    };
    for n in sizes {
        let creature = sinew::creature::Creature::new(n);
        let pose = creature.animation.sample(creature.body.skeleton.len(), 0.3);
        let (model, _) = sinew::anchor::build_model(
            creature.body,
            creature.skin,
            creature.params,
            Default::default(),
        )
        .expect("the creature builds");
        let input = model.frame_input(&pose);
        let mut frames = vec![Default::default(); model.packed.slices.len()];
        let mut anchors = vec![[0.0f32; 4]; model.vertex_count()];
        sinew::cpu::virtual_anchors(&model, &input, &mut frames, &mut anchors);
        let mut x = anchors.clone();
        let mut scratch = Vec::new();
        sinew::cpu::relax(
            &model.relax_params,
            &anchors,
            model.spring_offsets(),
            &model.springs,
            &mut x,
            &mut scratch,
            model.params.iterations,
            model.params.check_every,
        );
        let skin = &model.skin;
        let mut normals = vec![[0.0f32; 4]; x.len()];
        sinew::cpu::normals(
            &x,
            &skin.triangles,
            &skin.triangle_offsets,
            &skin.vertex_triangles,
            &mut normals,
        );
        let p = &model.contact_params;
        let mut grid = sinew::cpu::contact::ContactGrid::new(p);
        let mut push = vec![[0.0f32; 4]; x.len()];
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t0 = Instant::now();
            sinew::cpu::contact::contact_pushes(
                p,
                &x,
                &normals,
                &skin.triangles,
                &model.contact_rest,
                &model.contact_rest_normals,
                &mut grid,
                &mut push,
            );
            best = best.min(t0.elapsed().as_secs_f64() * 1e3);
        }
        let pushed = push.iter().filter(|q| q[..3] != [0.0; 3]).count();
        println!(
            "{} vertices, {} triangles, {} buckets x {} classes, cell side {:.4} of the extent: one step {best:.1} ms (best of 3), {pushed} vertices pushed",
            skin.vertex_count(),
            skin.triangles.len(),
            p.buckets,
            sinew::layout::NORMAL_CLASSES,
            f32::from_bits(grid.bounds[1]) / skin.extent(),
        );
    }
}

/// `contact_search frames DIR...`: the most edge–triangle crossings beyond the rest skin over
/// the creature's OBJ frames in each DIR (as `sinew demo --out DIR` writes them).
fn crossings(dirs: &[String]) {
    let skin = sinew::creature::Creature::new(20_000).skin;
    let rest = sinew::quality::edge_triangle_crossings(&skin.positions, &skin.triangles);
    for dir in dirs {
        let mut most = (0, String::new());
        let mut files: Vec<_> = std::fs::read_dir(format!("{dir}/frames"))
            .expect("a demo output folder")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        files.sort();
        for f in files {
            let mesh = sinew::io::obj::load_obj(&f).expect("an OBJ frame");
            let n = sinew::quality::crossings_beyond(&rest, &mesh.positions, &skin.triangles);
            print!("{n} ");
            if n > most.0 {
                most = (n, f.display().to_string());
            }
        }
        println!("{dir}: most crossings beyond rest {} ({})", most.0, most.1);
    }
}

/// `contact_search why FILE.obj`: for each crossing beyond rest in one creature frame, the
/// rest distance of the edge's vertices to the triangle (in thicknesses) and their mesh hops
/// to it.
fn why(file: &str) {
    let creature = sinew::creature::Creature::new(20_000);
    let skin = &creature.skin;
    let thickness = creature.params.contact_thickness;
    let rest = sinew::quality::edge_triangle_crossings(&skin.positions, &skin.triangles);
    let mesh = sinew::io::obj::load_obj(std::path::Path::new(file)).expect("an OBJ frame");
    let now = sinew::quality::edge_triangle_crossings(&mesh.positions, &skin.triangles);
    let hops = |from: u32, to: [u32; 3]| {
        let mut seen = std::collections::HashMap::from([(from, 0u32)]);
        let mut front = vec![from];
        for h in 1..=12 {
            let mut next = Vec::new();
            for &v in &front {
                for e in skin.ring(v as usize) {
                    let w = skin.neighbours[e];
                    if seen.insert(w, h).is_none() {
                        if to.contains(&w) {
                            return h;
                        }
                        next.push(w);
                    }
                }
            }
            front = next;
        }
        99
    };
    for &((a, b), t) in now.iter().filter(|c| rest.binary_search(c).is_err()) {
        let tri = skin.triangles[t as usize];
        let [p, q, r] = tri.map(|k| skin.positions[k as usize].to_array());
        let line: Vec<String> = [a, b]
            .iter()
            .map(|&v| {
                let d = sinew::math::point_triangle_distance(
                    skin.positions[v as usize].to_array(),
                    p,
                    q,
                    r,
                );
                format!("v{v} rest {:.1} hops {}", d / thickness, hops(v, tri))
            })
            .collect();
        let x = mesh.positions[a as usize];
        println!(
            "{} | t{t} at ({:.2}, {:.2}, {:.2})",
            line.join(" ; "),
            x.x,
            x.y,
            x.z
        );
    }
}
