use super::*;
use crate::rng::{SimRng, unit_f64};
use rand::SeedableRng;

/// A map of 1 m pixels from rows listed north to south (as they are read).
fn map(rows_north_first: &[&[f64]]) -> HeightMap {
    let rows = rows_north_first.len();
    let cols = rows_north_first[0].len();
    let heights_m = rows_north_first.iter().rev().flat_map(|r| r.iter().copied()).collect();
    HeightMap { origin_m: [0.0, 0.0], pixel_m: 1.0, rows, cols, heights_m }
}

#[test]
fn a_wall_between_two_points_blocks_below_its_top_and_not_above() {
    // A 10 m wall in column 2 of a 5 x 1 strip.
    let m = map(&[&[0.0, 0.0, 10.0, 0.0, 0.0]]);
    assert!(!m.line_of_sight([0.5, 0.5, 0.0], [4.5, 0.5, 15.0]), "at the wall (x 2..3) the segment is at 5.6-9.4 m");
    assert!(!m.line_of_sight([0.5, 0.5, 5.0], [4.5, 0.5, 15.0]), "8.75 m at x = 2: blocked");
    assert!(m.line_of_sight([0.5, 0.5, 10.0], [4.5, 0.5, 12.0]), "above the wall all along");
    // Exactly at the roof's height at the wall's near face: grazing, LoS.
    // From (0.5, 0, 0) to (4.5, 20): height at x = 2 is 7.5, at x = 3 is 12.5.
    assert!(!m.line_of_sight([0.5, 0.5, 0.0], [4.5, 0.5, 20.0]));
    // Height 10 exactly at x = 2 (the wall's west face): from (0.5, .., 0) rising 10 m over 1.5 m.
    assert!(m.line_of_sight([0.5, 0.5, 0.0], [2.0, 0.5, 10.0]), "ends on the wall's top edge");
    assert!(m.line_of_sight([0.5, 0.5, 0.0], [4.5, 0.5, 80.0 / 3.0]), "touches the top edge at x = 2");
    assert!(!m.line_of_sight([0.5, 0.5, 0.0], [4.5, 0.5, 80.0 / 3.0 - 1e-9]), "just below it");
}

#[test]
fn a_point_on_a_roof_edge_sees_and_a_segment_along_a_street_is_clear() {
    // Two 20 m blocks with a street (column 2) between them.
    let m = map(&[&[20.0, 20.0, 0.0, 20.0, 20.0], &[20.0, 20.0, 0.0, 20.0, 20.0], &[20.0, 20.0, 0.0, 20.0, 20.0]]);
    // On the roof's edge (x = 2, y = 1.5, 20 m) to a user in the street.
    assert!(m.line_of_sight([2.0, 1.5, 20.0], [2.5, 0.5, 0.0]));
    // Along the street's centre line, low: clear.
    assert!(m.line_of_sight([2.5, 0.1, 1.0], [2.5, 2.9, 3.0]));
    // Along the street's west wall (x = 2 exactly, on the boundary): clear.
    assert!(m.line_of_sight([2.0, 0.2, 0.0], [2.0, 2.8, 5.0]));
    // Along the boundary inside the west block (x = 1, between two 20 m
    // pixels): blocked.
    assert!(!m.line_of_sight([1.0, 0.2, 0.0], [1.0, 2.8, 5.0]));
    // Across the east block at 10 m: blocked; above it: clear.
    assert!(!m.line_of_sight([2.5, 1.5, 10.0], [4.9, 1.5, 10.0]));
    assert!(m.line_of_sight([2.5, 1.5, 20.0], [4.9, 1.5, 21.0]));
    // Straight up from the street, and from a roof corner.
    assert!(m.line_of_sight([2.5, 1.5, 0.0], [2.5, 1.5, 100.0]));
    assert!(m.line_of_sight([2.0, 1.0, 0.0], [2.0, 1.0, 100.0]), "a corner touching the street");
    assert!(!m.line_of_sight([1.0, 1.0, 0.0], [1.0, 1.0, 100.0]), "inside the block");
}

#[test]
fn a_diagonal_through_a_corner_does_not_touch_the_pixels_beside_it() {
    // 30 m buildings at (col 1, row 0) and (col 0, row 1), meeting at the
    // point (1, 1): the diagonal from (0.5, 0.5) to (1.5, 1.5) passes
    // between them through that point only.
    let m = map(&[&[30.0, 0.0], &[0.0, 30.0]]);
    assert_eq!((m.pixel(1, 0), m.pixel(0, 1), m.pixel(0, 0), m.pixel(1, 1)), (30.0, 30.0, 0.0, 0.0));
    assert!(m.line_of_sight([0.5, 0.5, 1.0], [1.5, 1.5, 1.0]));
    // Shifted off the corner by 1e-9, it cuts a corner of a building.
    assert!(!m.line_of_sight([0.5, 0.5 + 1e-9, 1.0], [1.5, 1.5 + 1e-9, 1.0]));
}

/// The brute force: the segment sampled at many points, each tested
/// against the pixel holding it (points exactly on a boundary are avoided
/// by the random, generic coordinates).
fn march(m: &HeightMap, a: [f64; 3], b: [f64; 3], n: usize) -> bool {
    (0..=n).all(|i| {
        let t = i as f64 / n as f64;
        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        a[2] + t * (b[2] - a[2]) >= m.height_at(p)
    })
}

#[test]
fn the_march_agrees_with_a_fine_step_brute_force_on_random_maps() {
    let mut rng = SimRng::seed_from_u64(11);
    let (mut blocked, mut clear, mut near) = (0, 0, 0);
    for _ in 0..3000 {
        let (rows, cols) = (2 + (unit_f64(&mut rng) * 8.0) as usize, 2 + (unit_f64(&mut rng) * 8.0) as usize);
        let heights_m = (0..rows * cols)
            .map(|_| if unit_f64(&mut rng) < 0.5 { 0.0 } else { (unit_f64(&mut rng) * 40.0).round() })
            .collect();
        let m = HeightMap { origin_m: [10.0, -5.0], pixel_m: 3.0, rows, cols, heights_m };
        let far = m.far_corner_m();
        let point = |rng: &mut SimRng, z_max: f64| {
            [10.0 + unit_f64(rng) * (far[0] - 10.0), -5.0 + unit_f64(rng) * (far[1] + 5.0), unit_f64(rng) * z_max]
        };
        let (a, b) = (point(&mut rng, 5.0), point(&mut rng, 60.0));
        let got = m.line_of_sight(a, b);
        let fine = march(&m, a, b, 200_000);
        if got != fine {
            // The only disagreement a march allows: a blocking stretch
            // shorter than its step. A march 20x finer must then agree.
            near += 1;
            assert_eq!(got, march(&m, a, b, 4_000_000), "{m:?} from {a:?} to {b:?}");
        }
        if got { clear += 1 } else { blocked += 1 }
    }
    assert!(blocked > 500 && clear > 500, "{blocked} blocked, {clear} clear");
    assert!(near < 10, "{near} cases needed the finer march");
}

#[test]
fn npy_round_trips_and_bad_files_are_named() {
    let m = map(&[&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.5]]);
    let bytes = m.to_npy();
    assert_eq!(HeightMap::from_npy(&bytes, [0.0, 0.0], 1.0).unwrap(), m);
    // A header numpy writes for float32.
    let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (1, 2), }";
    let mut f32_file = b"\x93NUMPY\x01\x00".to_vec();
    f32_file.extend_from_slice(&(header.len() as u16).to_le_bytes());
    f32_file.extend_from_slice(header.as_bytes());
    f32_file.extend_from_slice(&1.5f32.to_le_bytes());
    f32_file.extend_from_slice(&2.0f32.to_le_bytes());
    assert_eq!(HeightMap::from_npy(&f32_file, [0.0, 0.0], 1.0).unwrap().heights_m, vec![1.5, 2.0]);
    let err = |b: &[u8]| HeightMap::from_npy(b, [0.0, 0.0], 1.0).unwrap_err().to_string();
    assert!(err(b"P6 not numpy").contains("magic"));
    assert!(err(&bytes[..bytes.len() - 3]).contains("truncated"));
    assert!(err(&f32_file.iter().map(|&c| if c == b'4' { b'2' } else { c }).collect::<Vec<_>>()).contains("dtype"));
    let mut nan = m.clone();
    nan.heights_m[4] = f64::NAN;
    assert!(err(&nan.to_npy()).contains("row 1, column 1"), "{}", err(&nan.to_npy()));
    let mut neg = m.clone();
    neg.heights_m[0] = -1.0;
    assert!(err(&neg.to_npy()).contains("-1"));
}

#[test]
fn the_march_by_blocks_decides_as_the_pixel_march() {
    let mut rng = SimRng::seed_from_u64(12);
    let (mut blocked, mut clear) = (0, 0);
    for case in 0..20_000 {
        let (rows, cols) = (1 + (unit_f64(&mut rng) * 40.0) as usize, 1 + (unit_f64(&mut rng) * 40.0) as usize);
        // Low streets and a few towers, so that blocks are skipped and not.
        let heights_m = (0..rows * cols)
            .map(|_| {
                let u = unit_f64(&mut rng);
                if u < 0.6 {
                    0.0
                } else if u < 0.97 {
                    (unit_f64(&mut rng) * 20.0).round()
                } else {
                    60.0
                }
            })
            .collect();
        let m = HeightMap { origin_m: [0.0, 0.0], pixel_m: 1.0, rows, cols, heights_m };
        let blocks = Blocks::of(&m);
        // Whole and half coordinates often (corners, boundaries), some
        // outside the map, the transmitter high and the receiver low.
        let coord = |rng: &mut SimRng, n: usize| {
            let x = -3.0 + unit_f64(rng) * (n as f64 + 6.0);
            match case % 3 {
                0 => x.round(),
                1 => (2.0 * x).round() / 2.0,
                _ => x,
            }
        };
        let a = [coord(&mut rng, cols), coord(&mut rng, rows), 10.0 + unit_f64(&mut rng) * 90.0];
        let b = [coord(&mut rng, cols), coord(&mut rng, rows), unit_f64(&mut rng) * 3.0];
        let (c, d) = if case % 5 == 0 { (b, a) } else { (a, b) };
        let want = m.line_of_sight(c, d);
        assert_eq!(m.line_of_sight_in(Some(&blocks), c, d), want, "{m:?} from {c:?} to {d:?}");
        if want { clear += 1 } else { blocked += 1 }
    }
    assert!(blocked > 2000 && clear > 2000, "{blocked} blocked, {clear} clear");
}
