//! PNG pictures side by side, as `sinew deform --render` lays out its own contact sheets.
//! docs/horse.png (README) is made with it from two `deform --render` runs, one of the fitted
//! rig without its animation (the rest pose) and one of Gallop frame 6:
//!
//!     cargo run --release -- fit ../shared/data/horse/Horse.gltf --clip Gallop --out h/horse.rig.json
//!     # h/rest.rig.json: the same file without its "animation"
//!     cargo run --release -- deform h/rest.rig.json --render --out h/rest
//!     cargo run --release -- deform h/horse.rig.json --frames 6..7 --render --out h/gallop
//!     cargo run --release --example contact_sheet -- docs/horse.png 2 \
//!         h/rest/pictures/anatomy_0000.png h/gallop/pictures/anatomy_0006.png \
//!         h/rest/pictures/skin_0000.png h/gallop/pictures/skin_0006.png
//!
//! Usage: `contact_sheet OUT.png COLUMNS IN.png...`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [out, columns, inputs @ ..] = args.as_slice() else {
        return Err("usage: contact_sheet OUT.png COLUMNS IN.png...".into());
    };
    let columns: usize = columns.parse()?;
    let images = inputs
        .iter()
        .map(|p| image::open(p).map(|i| i.to_rgba8()))
        .collect::<Result<Vec<_>, _>>()?;
    sinew::render::write_png(
        std::path::Path::new(out),
        &sinew::render::contact_sheet(&images, columns),
    )?;
    Ok(())
}
