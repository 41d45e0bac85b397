//! Measurement script (issue 12): how long the rest search for the contact pairs and the rest
//! gaps takes on the creature at the resolutions given (default 20,000), and how full the lists
//! are: `cargo run --release --example contact_search -- 20000 100000`. With `frames DIR...`:
//! the most crossings beyond rest over the OBJ frames `sinew demo --out DIR` wrote; with
//! `why FILE.obj`: for each crossing of one creature frame, whether its vertices hold the
//! triangle as a pair, their rest distance (in thicknesses) and mesh hops to it.
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("frames") {
        return crossings(&args[1..]);
    }
    if args.first().map(String::as_str) == Some("why") {
        return why(&args[1]);
    }
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![20_000]
    } else {
        sizes
    };
    for n in sizes {
        let creature = sinew::creature::Creature::new(n);
        let skin = &creature.skin;
        let thickness = creature.params.contact_thickness;
        let t0 = Instant::now();
        let (offsets, entries) = sinew::skin::contact::candidates(skin, thickness);
        let pairs = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let gaps = sinew::skin::contact::rest_gaps(skin, 10.0 * thickness);
        let gap_time = t0.elapsed().as_secs_f64();
        println!(
            "{} vertices: pairs {pairs:.2} s ({} entries, {:.1} a vertex), rest gaps {gap_time:.2} s ({} with a gap)",
            skin.vertex_count(),
            entries.len(),
            entries.len() as f64 / (offsets.len() - 1) as f64,
            gaps.iter().filter(|g| g.is_finite()).count()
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

/// `contact_search why FILE.obj`: for each crossing beyond rest in one creature frame, whether
/// the edge's vertices hold the triangle as a contact pair, their rest distance to it (in
/// thicknesses), their mesh hops to it, and their height (y) and side (x).
fn why(file: &str) {
    let creature = sinew::creature::Creature::new(20_000);
    let skin = &creature.skin;
    let thickness = creature.params.contact_thickness;
    let (offsets, entries) = sinew::skin::contact::candidates(skin, thickness);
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
                let list = &entries[offsets[v as usize] as usize..offsets[v as usize + 1] as usize];
                let pair = list.iter().any(|e| e[0] == t);
                let d = sinew::math::point_triangle_distance(
                    skin.positions[v as usize].to_array(),
                    p,
                    q,
                    r,
                );
                format!(
                    "v{v} pair {} rest {:.1} hops {}",
                    pair as u8,
                    d / thickness,
                    hops(v, tri)
                )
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
