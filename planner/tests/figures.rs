//! The coordination-space figure shows what the planner computes: its collision-region
//! pixels are where the planner's collision test says, and neither plan is drawn over
//! the region.

use std::path::Path as FsPath;

use paracord_planner::export::{schedule_json, RoadmapSize};
use paracord_planner::figures::coordination::{write_coordination, Layout};
use paracord_planner::figures::{style, Inputs};
use paracord_planner::saved::read_schedule;
use paracord_planner::scenario::Scenario;
use plotters::style::RGBColor;

fn decode(path: &FsPath) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn is(px: &[u8], c: RGBColor) -> bool {
    px == [c.0, c.1, c.2]
}

#[test]
fn collision_pixels_match_the_planner_and_plans_avoid_them() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../config/paper-experiment.toml"
    );
    let mut sc = Scenario::load(FsPath::new(file)).unwrap();
    sc.params.samples = 300;
    let out = paracord_planner::plan(&sc, &mut |_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let size = RoadmapSize {
        vertices: out.roadmap.len(),
        edges: out.roadmap.edges.len(),
    };
    for (name, sol, objective) in [
        ("schedule.json", &out.time_safety, "time+safety"),
        ("schedule-time-only.json", &out.time_only, "time-only"),
    ] {
        let text = schedule_json(&sc, &sol.profile, &sol.metrics, objective, sol.mu, size);
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let safe = read_schedule(&dir.path().join("schedule.json")).unwrap();
    let fast = read_schedule(&dir.path().join("schedule-time-only.json")).unwrap();
    style::init_font();
    let mut files = Vec::new();
    let layout: Layout = write_coordination(
        dir.path(),
        &Inputs {
            safe: &safe,
            fast: &fast,
            roadmap: None,
            trace: None,
        },
        &mut files,
    )
    .unwrap();
    let (w, h, rgb) = decode(&dir.path().join("coordination.png"));
    let space = out.space.pair(0, 1);
    let fleet = space.fleet();
    let colliding = |px: i32, py: i32| {
        layout
            .state_at_pixel(px, py)
            .map(|(x, y)| fleet.first_collision(&[x, y], space.margin, &[]).is_some())
    };
    let (mut region, mut interior) = (0, 0);
    // Skip the outermost pixel row and column of the plotting area, where the axes are.
    for py in layout.top + 1..layout.top + layout.height as i32 - 1 {
        for px in layout.left + 1..layout.left + layout.width as i32 - 1 {
            let i = ((py as u32 * w + px as u32) * 3) as usize;
            let pixel = &rgb[i..i + 3];
            let here = colliding(px, py).unwrap();
            let around: Vec<bool> = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                .filter_map(|(dx, dy)| colliding(px + dx, py + dy))
                .collect();
            let all_colliding = around.iter().all(|c| *c);
            let any_colliding = around.iter().any(|c| *c);
            if is(pixel, style::COLLISION) {
                region += 1;
                assert!(
                    any_colliding,
                    "pixel ({px}, {py}) is drawn as collision but the planner says free there"
                );
            }
            if all_colliding {
                interior += 1;
                assert!(
                    is(pixel, style::COLLISION),
                    "pixel ({px}, {py}) is inside the collision region but drawn {pixel:?}"
                );
            }
            if is(pixel, style::TIME_ONLY) || is(pixel, style::TIME_SAFETY) {
                assert!(
                    !here || !all_colliding,
                    "a plan is drawn over the collision region at ({px}, {py})"
                );
            }
        }
    }
    assert!(
        h > 0 && region > 1000 && interior > 1000,
        "expected a visible collision region ({region} px)"
    );
    assert!(files.iter().all(|f| f.exists()));
}
