//! `model.png`, the icon tools show for an FMU: a schematic of the shaking
//! table (controller, servo valve and cylinder, oil-column coupling, table on
//! rollers, specimen), with the part the FMU models drawn in colour and the
//! rest in grey. Drawn here, encoded without timestamps, so the same FMU
//! always gets the same bytes.

use plotters::prelude::*;

/// Side of the square icon [px].
pub const SIZE: u32 = 256;

/// Which part of the schematic an FMU models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// ShakingTable: actuator, coupling, table and the built-in specimen.
    Plant,
    /// DobController: the controller and its signals.
    Controller,
    /// Specimen: a shear building on the table.
    Specimen,
}

impl Part {
    /// The part a modelIdentifier of this workspace stands for.
    pub fn of(model_identifier: &str) -> Option<Part> {
        match model_identifier {
            "ShakingTable" => Some(Part::Plant),
            "DobController" => Some(Part::Controller),
            "Specimen" => Some(Part::Specimen),
            _ => None,
        }
    }
}

const GREY: RGBColor = RGBColor(190, 190, 190);
const PLANT: RGBColor = RGBColor(31, 119, 180);
const CONTROLLER: RGBColor = RGBColor(230, 120, 20);
const SPECIMEN: RGBColor = RGBColor(44, 160, 44);

/// The PNG bytes of the icon for `part`.
pub fn model_png(part: Part) -> Result<Vec<u8>, String> {
    let mut rgb = vec![0u8; (SIZE * SIZE * 3) as usize];
    draw(&mut rgb, part).map_err(|e| format!("model.png: drawing: {e}"))?;
    let mut png = Vec::new();
    let mut enc = png::Encoder::new(&mut png, SIZE, SIZE);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(|e| format!("model.png: {e}"))?;
    w.write_image_data(&rgb).map_err(|e| format!("model.png: {e}"))?;
    w.finish().map_err(|e| format!("model.png: {e}"))?;
    Ok(png)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type Drawn = Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

fn draw(rgb: &mut [u8], part: Part) -> Drawn {
    let whole: Area = BitMapBackend::with_buffer(rgb, (SIZE, SIZE)).into_drawing_area();
    whole.fill(&WHITE)?;
    // The schematic spans y = 12..214: centred.
    let root = whole.shrink((0, 17), (SIZE, SIZE - 17));
    let colour = |p: Part, c: RGBColor| if p == part { c } else { GREY };
    let (plant, controller, specimen) =
        (colour(Part::Plant, PLANT), colour(Part::Controller, CONTROLLER), colour(Part::Specimen, SPECIMEN));
    let line = |c: RGBColor, w: u32| ShapeStyle { color: c.to_rgba(), filled: false, stroke_width: w };
    let fill = |c: RGBColor| ShapeStyle { color: c.mix(0.25), filled: true, stroke_width: 1 };

    // Ground and its hatching.
    root.draw(&PathElement::new(vec![(8, 204), (248, 204)], line(BLACK, 3)))?;
    for x in (12..248).step_by(14) {
        root.draw(&PathElement::new(vec![(x, 214), (x + 10, 204)], line(BLACK, 1)))?;
    }
    // Reaction wall, cylinder and servo valve.
    root.draw(&Rectangle::new([(8, 120), (18, 204)], fill(BLACK)))?;
    root.draw(&Rectangle::new([(18, 150), (80, 188)], fill(plant)))?;
    root.draw(&Rectangle::new([(18, 150), (80, 188)], line(plant, 3)))?;
    root.draw(&Rectangle::new([(55, 154), (62, 184)], fill(plant)))?; // piston
    root.draw(&PathElement::new(vec![(62, 169), (104, 169)], line(plant, 4)))?; // rod
    root.draw(&Rectangle::new([(32, 128), (66, 150)], fill(plant)))?;
    root.draw(&Rectangle::new([(32, 128), (66, 150)], line(plant, 3)))?;
    // Oil-column and joint stiffness: a spring from rod to table.
    let zig: Vec<(i32, i32)> = (0..=8)
        .map(|i| {
            (
                104 + i * 3,
                if i == 0 || i == 8 {
                    169
                } else if i % 2 == 0 {
                    162
                } else {
                    176
                },
            )
        })
        .collect();
    root.draw(&PathElement::new(zig, line(plant, 2)))?;
    // Table on rollers.
    root.draw(&Rectangle::new([(128, 162), (240, 182)], fill(plant)))?;
    root.draw(&Rectangle::new([(128, 162), (240, 182)], line(plant, 3)))?;
    for x in [148, 220] {
        root.draw(&Circle::new((x, 193), 10, line(plant, 3)))?;
    }
    // The specimen: the plant's built-in one-storey specimen, or Specimen.fmu's
    // two-storey building.
    let storeys: &[(i32, i32)] = if part == Part::Specimen { &[(118, 102), (74, 58)] } else { &[(104, 84)] };
    let c = if part == Part::Plant { plant } else { specimen };
    let mut below = 162;
    for &(bottom, top) in storeys {
        for x in [164, 204] {
            root.draw(&PathElement::new(vec![(x, below), (x, bottom)], line(c, 3)))?;
        }
        root.draw(&Rectangle::new([(156, top), (212, bottom)], fill(c)))?;
        root.draw(&Rectangle::new([(156, top), (212, bottom)], line(c, 3)))?;
        below = top;
    }
    // The controller: command down to the valve, the table's acceleration back.
    root.draw(&Rectangle::new([(20, 22), (92, 72)], fill(controller)))?;
    root.draw(&Rectangle::new([(20, 22), (92, 72)], line(controller, 3)))?;
    root.draw(&PathElement::new(vec![(48, 72), (48, 128)], line(controller, 3)))?;
    root.draw(&Polygon::new(vec![(41, 116), (55, 116), (48, 128)], controller.filled()))?;
    root.draw(&PathElement::new(vec![(232, 162), (232, 12), (56, 12), (56, 22)], line(controller, 2)))?;
    root.draw(&Polygon::new(vec![(50, 16), (62, 16), (56, 24)], controller.filled()))?;
    // The controller's block diagram in brief: two boxes in a loop.
    root.draw(&Rectangle::new([(30, 34), (52, 58)], line(controller, 2)))?;
    root.draw(&Rectangle::new([(62, 34), (84, 58)], line(controller, 2)))?;
    root.draw(&PathElement::new(vec![(52, 46), (62, 46)], line(controller, 2)))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG of SIZE², the same bytes each time, different for each part,
    /// with the part's colour present.
    #[test]
    fn each_part_has_its_own_reproducible_icon() {
        let plant = model_png(Part::Plant).unwrap();
        assert_eq!(&plant[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(plant, model_png(Part::Plant).unwrap());
        assert_ne!(plant, model_png(Part::Controller).unwrap());
        assert_ne!(plant, model_png(Part::Specimen).unwrap());
        let mut rgb = vec![0u8; (SIZE * SIZE * 3) as usize];
        draw(&mut rgb, Part::Controller).unwrap();
        let has = |c: RGBColor| rgb.chunks_exact(3).any(|p| p == [c.0, c.1, c.2]);
        assert!(has(CONTROLLER) && has(GREY) && !has(PLANT), "the controller's icon colours only the controller");
    }
}
