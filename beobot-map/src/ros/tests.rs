use super::*;
use proptest::prelude::*;

const YAML: &str = "image: map.pgm\nresolution: 0.5\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n\
                    occupied_thresh: 0.65\nfree_thresh: 0.196\n";

fn yaml() -> MapYaml {
    MapYaml::parse(YAML).unwrap()
}

fn kind(r: Result<impl std::fmt::Debug, RosMapError>) -> RosMapErrorKind {
    r.unwrap_err().kind
}

#[test]
fn yaml_fields_parse() {
    let y = yaml();
    assert_eq!(y.image, "map.pgm");
    assert_eq!(y.resolution, 0.5);
    assert_eq!(y.origin, [1.0, -2.0, 0.0]);
    assert!(!y.negate);
    assert_eq!((y.occupied_thresh, y.free_thresh), (0.65, 0.196));
    assert_eq!(y.mode, MapMode::Trinary);
    // Comments, quotes, a document marker and mode are accepted.
    let y2 = MapYaml::parse(
        "---\n# a map\nimage: \"my map.pgm\" # quoted\nresolution: 0.05\n\
         origin: [ -10, -10, 0 ]\nnegate: 1\noccupied_thresh: 0.6\nfree_thresh: 0.2\nmode: scale\n",
    )
    .unwrap();
    assert_eq!(y2.image, "my map.pgm");
    assert!(y2.negate);
    assert_eq!(y2.mode, MapMode::Scale);
    assert_eq!(MapYaml::parse(&y2.to_yaml()).unwrap(), y2);
}

#[test]
fn yaml_errors_name_the_key() {
    let without = |key: &str| {
        YAML.lines()
            .filter(|l| !l.starts_with(key))
            .collect::<Vec<_>>()
            .join("\n")
    };
    for key in [
        "image",
        "resolution",
        "origin",
        "negate",
        "occupied_thresh",
        "free_thresh",
    ] {
        assert_eq!(
            kind(MapYaml::parse(&without(key))),
            RosMapErrorKind::MissingKey(key)
        );
    }
    assert_eq!(
        kind(MapYaml::parse(&format!("{YAML}color: red\n"))),
        RosMapErrorKind::UnknownKey {
            line: 7,
            key: "color".into()
        }
    );
    assert_eq!(
        kind(MapYaml::parse(&format!("{YAML}no colon here\n"))),
        RosMapErrorKind::YamlSyntax { line: 7 }
    );
    let with = |from: &str, to: &str| MapYaml::parse(&YAML.replace(from, to));
    assert_eq!(
        kind(with("[1.0, -2.0, 0.0]", "[1.0, -2.0, 0.5]")),
        RosMapErrorKind::Rotated(0.5)
    );
    for (from, to, key) in [
        ("resolution: 0.5", "resolution: 0", "resolution"),
        ("resolution: 0.5", "resolution: nan", "resolution"),
        ("free_thresh: 0.196", "free_thresh: 0.7", "free_thresh"),
        (
            "occupied_thresh: 0.65",
            "occupied_thresh: 1.5",
            "occupied_thresh",
        ),
        ("negate: 0", "negate: 2", "negate"),
        ("[1.0, -2.0, 0.0]", "[1.0, -2.0]", "origin"),
        ("[1.0, -2.0, 0.0]", "[1e30, -2.0, 0.0]", "origin"),
    ] {
        match kind(with(from, to)) {
            RosMapErrorKind::BadValue { key: k, .. } => assert_eq!(k, key, "{to}"),
            other => panic!("{to}: {other:?}"),
        }
    }
    assert!(matches!(
        kind(MapYaml::parse(&" ".repeat(MAX_YAML_BYTES + 1))),
        RosMapErrorKind::YamlTooLarge(_)
    ));
}

/// A 3 × 2 P5 image, top row first.
fn pgm(top: [u8; 3], bottom: [u8; 3]) -> Vec<u8> {
    let mut v = b"P5\n# comment\n3 2\n255\n".to_vec();
    v.extend(top);
    v.extend(bottom);
    v
}

#[test]
fn trinary_thresholds_and_row_order() {
    // 254: occ = 1/255 < 0.196 → free. 0: occ = 1 → occupied. 205: occ = 50/255 = 0.196 08,
    // not below 0.196 → unknown (the value map_saver writes for unknown). 89: occ = 0.65098 >
    // 0.65 → occupied; 90: occ = 0.647 → unknown.
    let g = decode_map(&yaml(), &pgm([254, 0, 205], [89, 90, 205])).unwrap();
    assert_eq!((g.width(), g.height(), g.resolution()), (3, 2, 0.5));
    assert_eq!(g.origin(), Point2::new(1.0, -2.0));
    // Image row 0 (top) is grid row 1.
    assert_eq!(
        g.cells(),
        &[OCCUPIED, UNKNOWN, UNKNOWN, FREE, OCCUPIED, UNKNOWN]
    );
    // The grid cell of the lower-left pixel starts at the origin.
    assert_eq!(g.cell_of(Point2::new(1.1, -1.9)), Some((0, 0)));
}

#[test]
fn negate_scale_and_raw_modes() {
    let mut y = yaml();
    y.negate = true;
    let g = decode_map(&y, &pgm([254, 0, 205], [0, 0, 0])).unwrap();
    assert_eq!(&g.cells()[3..], &[OCCUPIED, FREE, OCCUPIED]); // 205/255 = 0.804 > 0.65
    y.negate = false;
    y.mode = MapMode::Scale;
    // 153: occ = 102/255 = 0.4 → (0.4 − 0.196) / (0.65 − 0.196) = 0.449 34.
    let g = decode_map(&y, &pgm([153, 254, 0], [0, 0, 0])).unwrap();
    assert!((g.cells()[3] - 0.449_339).abs() < 1e-5, "{}", g.cells()[3]);
    assert_eq!(&g.cells()[4..], &[FREE, OCCUPIED]);
    y.mode = MapMode::Raw;
    let g = decode_map(&y, &pgm([50, 100, 255], [0, 0, 0])).unwrap();
    assert_eq!(&g.cells()[3..], &[0.5, 1.0, UNKNOWN]);
    assert_eq!(
        kind(decode_map(&y, &pgm([50, 150, 255], [0, 0, 0]))),
        RosMapErrorKind::BadPixel {
            col: 1,
            row: 0,
            value: 150
        }
    );
}

#[test]
fn ascii_and_sixteen_bit_images() {
    let g = decode_map(&yaml(), b"P2\n3 2\n255\n254 0 205\n# c\n0 0 254\n").unwrap();
    assert_eq!(
        g.cells(),
        &[OCCUPIED, OCCUPIED, FREE, FREE, OCCUPIED, UNKNOWN]
    );
    let mut p16 = b"P5 3 1 65535\n".to_vec();
    for v in [65535u16, 0, 60000] {
        p16.extend(v.to_be_bytes());
    }
    let g = decode_map(&yaml(), &p16).unwrap();
    // 60000: occ = 0.0845 → free.
    assert_eq!(g.cells(), &[FREE, OCCUPIED, FREE]);
}

#[test]
fn bad_images_get_errors() {
    let y = yaml();
    assert!(matches!(
        kind(decode_map(&y, b"P6\n1 1\n255\n\0\0\0")),
        RosMapErrorKind::BadImage(_)
    ));
    assert!(matches!(
        kind(decode_map(&y, b"P5\n3 x\n255\n")),
        RosMapErrorKind::BadImage(_)
    ));
    assert!(matches!(
        kind(decode_map(&y, b"P5\n3 2\n0\n")),
        RosMapErrorKind::BadImage(_)
    ));
    assert_eq!(
        kind(decode_map(&y, b"P5\n3 2\n255\n\x01\x02")),
        RosMapErrorKind::Truncated {
            expected: 6,
            actual: 2
        }
    );
    let mut long = pgm([0; 3], [0; 3]);
    long.extend(b"xyz");
    assert_eq!(
        kind(decode_map(&y, &long)),
        RosMapErrorKind::TrailingData(3)
    );
    let mut newline = pgm([0; 3], [0; 3]);
    newline.push(b'\n');
    assert!(decode_map(&y, &newline).is_ok());
    // A huge header is refused before allocating.
    assert!(matches!(
        kind(decode_map(&y, b"P5\n100000 100000\n255\n")),
        RosMapErrorKind::Grid(GridError::TooLarge { .. })
    ));
    assert!(matches!(
        kind(decode_map_with_limit(&y, &pgm([0; 3], [0; 3]), 5)),
        RosMapErrorKind::Grid(GridError::TooLarge { .. })
    ));
    assert!(matches!(
        kind(decode_map(&y, b"P5\n0 2\n255\n")),
        RosMapErrorKind::Grid(GridError::ZeroSize { .. })
    ));
}

#[test]
fn encode_writes_map_saver_shades() {
    let g = OccupancyGrid::from_cells(
        3,
        2,
        0.05,
        Point2::new(-10.0, -10.0),
        vec![FREE, 0.25, 0.26, OCCUPIED, 0.65, UNKNOWN],
    )
    .unwrap();
    let (y, bytes) = encode_map(&g, "out.pgm").unwrap();
    assert_eq!(y.image, "out.pgm");
    let header_end = bytes.len() - 6;
    // Top image row = grid row 1.
    assert_eq!(&bytes[header_end..], &[0, 0, 205, 254, 254, 205]);
    assert!(
        y.to_yaml()
            .starts_with("image: out.pgm\nresolution: 0.050000\norigin: [-10.000000, -10.000000, 0.000000]\nnegate: 0\n")
    );
    assert!(encode_map(&g, "").is_err());
}

#[test]
fn image_path_is_relative_to_the_yaml() {
    let y = yaml();
    assert_eq!(
        y.image_path(Path::new("maps/world.yaml")),
        PathBuf::from("maps/map.pgm")
    );
    assert_eq!(
        y.image_path(Path::new("world.yaml")),
        PathBuf::from("map.pgm")
    );
    let mut abs = y.clone();
    abs.image = "/data/m.pgm".into();
    assert_eq!(
        abs.image_path(Path::new("x/w.yaml")),
        PathBuf::from("/data/m.pgm")
    );
}

#[test]
fn nav_msgs_cells() {
    let g = OccupancyGrid::from_cells(
        2,
        2,
        0.1,
        Point2::new(0.5, 0.0),
        vec![UNKNOWN, FREE, 0.5, OCCUPIED],
    )
    .unwrap();
    let ros = RosOccupancyGrid::from_grid(&g).unwrap();
    assert_eq!(ros.data, vec![-1, 0, 50, 100]);
    assert_eq!((ros.info.width, ros.info.height), (2, 2));
    assert_eq!(ros.info.origin.position.x, 0.5);
    assert_eq!(ros.to_grid().unwrap(), g);
    let mut bad = ros.clone();
    bad.data[2] = 101;
    assert_eq!(
        kind(bad.to_grid()),
        RosMapErrorKind::BadCell {
            index: 2,
            value: 101
        }
    );
    bad.data[2] = -2;
    assert!(bad.to_grid().is_err());
    let mut short = ros.clone();
    short.data.pop();
    assert!(matches!(
        kind(short.to_grid()),
        RosMapErrorKind::Grid(GridError::CellCount { .. })
    ));
    let mut turned = ros;
    // 90° about z.
    turned.info.origin.orientation = RosQuaternion {
        x: 0.0,
        y: 0.0,
        z: std::f64::consts::FRAC_1_SQRT_2,
        w: std::f64::consts::FRAC_1_SQRT_2,
    };
    match kind(turned.to_grid()) {
        RosMapErrorKind::Rotated(yaw) => assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12),
        other => panic!("{other:?}"),
    }
}

const REAL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../testdata/maps/turtlebot3_world"
);

#[test]
fn real_map_server_map_loads_and_writes_back() {
    let text = std::fs::read_to_string(format!("{REAL}/map.yaml")).unwrap();
    let y = MapYaml::parse(&text).unwrap();
    let image = y.image_path(Path::new(&format!("{REAL}/map.yaml")));
    let bytes = std::fs::read(image).unwrap();
    let g = decode_map(&y, &bytes).unwrap();
    assert_eq!((g.width(), g.height()), (384, 384));
    assert_eq!(g.origin(), Point2::new(-10.0, -10.0));
    let count = |v: f32| g.cells().iter().filter(|&&c| c == v).count();
    // Shade counts of the raster (see testdata/maps/SOURCES.md).
    assert_eq!(
        (count(UNKNOWN), count(FREE), count(OCCUPIED)),
        (138_722, 7_939, 795)
    );
    // The world's center is open floor; image column 192 is wall at image rows 234-235,
    // which are grid rows 149 and 148 (y = -2.525 m and -2.575 m).
    assert_eq!(g.get(192, 191), Some(FREE));
    assert_eq!(g.get(192, 149), Some(OCCUPIED));
    assert_eq!(g.get(192, 148), Some(OCCUPIED));
    assert_eq!(g.cell_of(Point2::new(-0.375, -2.525)), Some((192, 149)));
    // Writing it back gives map_saver's raster byte for byte and the same description.
    let (y2, out) = encode_map(&g, "map.pgm").unwrap();
    let raster = |b: &[u8]| b[b.len() - 384 * 384..].to_vec();
    assert_eq!(raster(&out), raster(&bytes));
    assert_eq!(y2, y);
    assert_eq!(decode_map(&y2, &out).unwrap(), g);
}

fn trinary_grid() -> impl Strategy<Value = OccupancyGrid> {
    (1usize..12, 1usize..12).prop_flat_map(|(w, h)| {
        (
            prop::collection::vec(prop::sample::select(vec![FREE, OCCUPIED, UNKNOWN]), w * h),
            -100.0f32..100.0,
            -100.0f32..100.0,
            prop::sample::select(vec![0.01f32, 0.05, 0.1, 0.5]),
        )
            .prop_map(move |(cells, x, y, res)| {
                OccupancyGrid::from_cells(w, h, res, Point2::new(x, y), cells).unwrap()
            })
    })
}

proptest! {
    #[test]
    fn trinary_grids_round_trip_through_map_files(g in trinary_grid()) {
        let (y, pgm) = encode_map(&g, "m.pgm").unwrap();
        let y = MapYaml::parse(&y.to_yaml()).unwrap();
        let back = decode_map(&y, &pgm).unwrap();
        prop_assert_eq!((back.width(), back.height()), (g.width(), g.height()));
        prop_assert_eq!(back.cells(), g.cells());
        prop_assert!((back.origin() - g.origin()).norm() < 1e-5);
    }

    #[test]
    fn nav_msgs_data_round_trips(
        w in 1u32..10, h in 1u32..10, seed in prop::collection::vec(-1i8..=100, 100)
    ) {
        let data: Vec<i8> = seed.iter().copied().cycle().take((w * h) as usize).collect();
        let ros = RosOccupancyGrid {
            info: RosMapMetaData { resolution: 0.05, width: w, height: h, origin: RosPose::default() },
            data,
        };
        let back = RosOccupancyGrid::from_grid(&ros.to_grid().unwrap()).unwrap();
        prop_assert_eq!(back, ros);
    }

    #[test]
    fn any_bytes_decode_or_fail_cleanly(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = decode_map(&yaml(), &bytes);
        let mut p5 = b"P5\n4 4\n255\n".to_vec();
        p5.extend(&bytes);
        let _ = decode_map(&yaml(), &p5);
    }

    #[test]
    fn any_text_parses_or_fails_cleanly(text in "\\PC{0,200}") {
        let _ = MapYaml::parse(&text);
        let _ = MapYaml::parse(&format!("{YAML}{text}"));
    }
}
