//! Mesh parts: a box and the built-in mug written as OBJ meshes behave as their primitive
//! twins (masks, depth, grasp success), and bad mesh files are refused naming the file.

use std::path::{Path, PathBuf};

use afford_env::{
    Catalogue, EnvConfig, EnvError, Geometry, GraspEnv, MeshGeometry, Normals, ObjectSpec, box_obj,
    find_object, mug_obj,
};

/// `text` written as `name` in `dir`.
fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("temporary file");
    path
}

fn mesh_geometry(file: PathBuf, normals: Normals) -> Geometry {
    Geometry::Mesh(MeshGeometry {
        file,
        scale: 1.0,
        normals,
        decomposition: Default::default(),
    })
}

/// Renders the scenes of `seeds` in both worlds and checks masks and depth agree.
fn compare_renders(primitive: &mut GraspEnv, mesh: &mut GraspEnv, seeds: &[u64], min_iou: f64) {
    for &seed in seeds {
        let a = primitive.reset(Some(seed)).0.clone();
        let b = mesh.reset(Some(seed)).0.clone();
        let (mut both, mut either) = (0usize, 0usize);
        for i in 0..a.mask.len() {
            let (ha, hb) = (a.mask[i] != 0, b.mask[i] != 0);
            both += (ha && hb) as usize;
            either += (ha || hb) as usize;
            if ha && hb {
                assert!(
                    (a.depth[i] - b.depth[i]).abs() <= 1e-3,
                    "seed {seed} pixel {i}: depth {} vs {}",
                    a.depth[i],
                    b.depth[i]
                );
            }
        }
        let iou = both as f64 / either as f64;
        assert!(either > 50, "seed {seed}: the object is hardly visible");
        assert!(iou >= min_iou, "seed {seed}: mask IoU {iou}");
    }
}

/// Grasp success at 5 of the primitive's mask pixels, the two worlds within 3 pooled standard
/// errors at each.
fn compare_success(primitive: &mut GraspEnv, mesh: &mut GraspEnv, seed: u64, samples: usize) {
    let obs = primitive.reset(Some(seed)).0.clone();
    mesh.reset(Some(seed));
    let pixels: Vec<[u32; 2]> = (0..obs.mask.len())
        .filter(|&i| obs.mask[i] != 0)
        .map(|i| [i as u32 % obs.width, i as u32 / obs.width])
        .collect();
    assert!(pixels.len() >= 5);
    for k in 0..5 {
        let pixel = pixels[(2 * k + 1) * pixels.len() / 10];
        let a = primitive.success_probability(pixel, samples, 11).unwrap();
        let b = mesh.success_probability(pixel, samples, 11).unwrap();
        let pooled = 0.5 * (a.p + b.p);
        let se = (2.0 * pooled * (1.0 - pooled) / samples as f64).sqrt();
        assert!(
            (a.p - b.p).abs() <= 3.0 * se,
            "pixel {pixel:?}: primitive {} vs mesh {} (3 SE = {})",
            a.p,
            b.p,
            3.0 * se
        );
    }
}

fn world(spec: ObjectSpec) -> GraspEnv {
    GraspEnv::with_objects(EnvConfig::default(), vec![spec]).unwrap()
}

/// The pink box, and its twin whose cuboid is an OBJ box written in `dir`.
fn box_and_mesh_twin(dir: &Path) -> (ObjectSpec, ObjectSpec) {
    let primitive = find_object("pink_box").unwrap().clone();
    let Geometry::Cuboid { half } = primitive.parts[0].geometry else {
        panic!("pink_box is a cuboid");
    };
    let mut spec = primitive.clone();
    spec.parts[0].geometry = mesh_geometry(write(dir, "box.obj", &box_obj(half)), Normals::Flat);
    (primitive, spec)
}

#[test]
fn a_box_mesh_behaves_as_the_primitive_box() {
    let dir = tempfile::tempdir().unwrap();
    let (primitive, spec) = box_and_mesh_twin(dir.path());
    let (mut a, mut b) = (world(primitive), world(spec));
    compare_renders(&mut a, &mut b, &[0, 1, 2], 0.98);
    compare_success(&mut a, &mut b, 0, 40);
}

#[test]
fn the_mug_as_one_non_convex_mesh_behaves_as_the_primitive_mug() {
    let dir = tempfile::tempdir().unwrap();
    let primitive = find_object("mug").unwrap().clone();
    let mut spec = primitive.clone();
    let mut part = spec.parts[0].clone();
    part.offset = [0.0; 3];
    part.geometry = mesh_geometry(
        write(dir.path(), "mug.obj", &mug_obj(256, None)),
        Normals::Smooth,
    );
    spec.parts = vec![part];
    let (mut a, mut b) = (world(primitive), world(spec));
    compare_renders(&mut a, &mut b, &[0, 1, 2], 0.97);
    compare_success(&mut a, &mut b, 0, 40);
}

#[test]
fn a_box_mesh_scaled_by_randomisation_behaves_as_the_primitive_box_scaled_so() {
    let dir = tempfile::tempdir().unwrap();
    let (primitive, spec) = box_and_mesh_twin(dir.path());
    let config = EnvConfig {
        randomize: afford_env::RandomizeConfig {
            scale: Some([0.8, 1.25]),
            ..Default::default()
        },
        ..EnvConfig::default()
    };
    let mut a = GraspEnv::with_objects(config.clone(), vec![primitive]).unwrap();
    let mut b = GraspEnv::with_objects(config, vec![spec]).unwrap();
    compare_renders(&mut a, &mut b, &[0, 1, 2], 0.98);
    compare_success(&mut a, &mut b, 1, 40);
}

#[test]
fn obj_materials_colour_their_triangles_and_a_missing_library_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // The box's first six triangles (three faces) are red, the others blue, by material.
    let mut obj = String::from("mtllib box.mtl\n");
    let mut faces = 0;
    for line in box_obj([0.03, 0.03, 0.03]).lines() {
        if line.starts_with("f ") {
            match faces {
                0 => obj.push_str("usemtl red\n"),
                6 => obj.push_str("usemtl blue\n"),
                _ => {}
            }
            faces += 1;
        }
        obj.push_str(line);
        obj.push('\n');
    }
    write(dir.path(), "box.obj", &obj);
    write(
        dir.path(),
        "box.mtl",
        "newmtl red\nKd 0.8 0.1 0.1\nnewmtl blue\nKd 0.1 0.1 0.8\n",
    );
    let mut spec = parse_with(dir.path(), "box.obj").unwrap().remove(0);
    spec.parts[0].colour = [40, 200, 40];
    let mut env = world(spec);
    let (mut red, mut blue, mut green) = (0, 0, 0);
    for seed in 0..4 {
        let obs = env.reset(Some(seed)).0;
        for (i, _) in obs.mask.iter().enumerate().filter(|(_, m)| **m != 0) {
            let [r, g, b] = [0, 1, 2].map(|c| u32::from(obs.rgb[3 * i + c]));
            red += (r > 2 * g.max(b)) as usize;
            blue += (b > 2 * r.max(g)) as usize;
            green += (g > 2 * r.max(b)) as usize;
        }
    }
    assert!(red > 100 && blue > 100, "red {red}, blue {blue}");
    assert_eq!(green, 0, "no triangle shows the part's own colour");
    // The library is part of the mesh's fingerprint: editing it makes another model.
    let before = afford_env::mesh_fingerprint(&dir.path().join("box.obj")).unwrap();
    write(
        dir.path(),
        "box.mtl",
        "newmtl red\nKd 0.9 0.1 0.1\nnewmtl blue\nKd 0.1 0.1 0.8\n",
    );
    let after = afford_env::mesh_fingerprint(&dir.path().join("box.obj")).unwrap();
    assert!(
        before.contains("box.mtl") && before != after,
        "{before} / {after}"
    );
    std::fs::remove_file(dir.path().join("box.mtl")).unwrap();
    match parse_with(dir.path(), "box.obj") {
        Err(EnvError::InvalidMesh { file, problem, .. }) => {
            assert!(file.ends_with("box.obj"), "{file}");
            assert!(
                problem.contains("box.mtl") && problem.contains("cannot read"),
                "{problem}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
}

const MESH_OBJECT: &str = r#"
[[object]]
name = "thing"
set = "test"
material = "plastic"
density = 500.0
friction = 0.5
restitution = 0.1

[[object.part]]
geometry = { kind = "mesh", file = "FILE", normals = "flat" }
colour = [200, 40, 40]
"#;

fn parse_with(dir: &Path, file: &str) -> Result<Vec<ObjectSpec>, EnvError> {
    let path = dir.join("user.toml");
    std::fs::write(&path, MESH_OBJECT.replace("FILE", file)).unwrap();
    Catalogue::load_file(&path)
}

#[test]
fn density_gives_the_mass_of_the_enclosed_volume() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "box.obj", &box_obj([0.05, 0.02, 0.03]));
    let objects = parse_with(dir.path(), "box.obj").unwrap();
    let volume = 0.1 * 0.04 * 0.06;
    assert!(
        (objects[0].mass - 500.0 * volume).abs() < 1e-6,
        "{}",
        objects[0].mass
    );
    assert_eq!(objects[0].size, [0.1, 0.04, 0.06]);
}

#[test]
fn bad_meshes_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let cube = box_obj([0.02; 3]);
    let open: String = cube
        .lines()
        .filter(|l| !l.starts_with("f 1 "))
        .map(|l| format!("{l}\n"))
        .collect();
    let cases: [(&str, String, Option<usize>); 9] = [
        ("empty.obj", String::new(), None),
        ("garbage.obj", "v 0 0 0\nf 1 2 x\n".into(), None),
        ("nan.obj", cube.replacen("v -0.02", "v nan", 1), Some(3)),
        ("open.obj", open, None),
        (
            "flat.obj",
            "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 2\n".into(),
            None,
        ),
        ("tiny.obj", box_obj([0.001; 3]), None),
        ("huge.obj", box_obj([0.5; 3]), None),
        ("degenerate.obj", format!("{cube}f 1 1 2\n"), None),
        ("box.ply", cube.clone(), None),
    ];
    for (name, text, line) in cases {
        write(dir.path(), name, &text);
        match parse_with(dir.path(), name) {
            Err(EnvError::InvalidMesh {
                file,
                line: l,
                problem,
            }) => {
                assert!(file.ends_with(name), "{name}: {file}");
                assert_eq!(l, line, "{name}: {problem}");
                assert!(!problem.contains('\n'), "{name}: {problem}");
            }
            other => panic!("{name}: expected a refusal, got {other:?}"),
        }
    }
    match parse_with(dir.path(), "missing.obj") {
        Err(EnvError::InvalidMesh { file, .. }) => assert!(file.ends_with("missing.obj")),
        other => panic!("missing: expected a refusal, got {other:?}"),
    }
}

#[test]
fn an_stl_mesh_loads_like_its_obj() {
    let dir = tempfile::tempdir().unwrap();
    let obj = box_obj([0.05, 0.02, 0.03]);
    // The same box as ASCII STL.
    let vertices: Vec<Vec<f64>> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
        .collect();
    let mut stl = String::from("solid box\n");
    for face in obj.lines().filter_map(|l| l.strip_prefix("f ")) {
        stl.push_str("facet normal 0 0 0\nouter loop\n");
        for i in face.split(' ') {
            let v = &vertices[i.parse::<usize>().unwrap() - 1];
            stl.push_str(&format!("vertex {} {} {}\n", v[0], v[1], v[2]));
        }
        stl.push_str("endloop\nendfacet\n");
    }
    stl.push_str("endsolid box\n");
    write(dir.path(), "box.obj", &obj);
    write(dir.path(), "box.stl", &stl);
    let a = parse_with(dir.path(), "box.obj").unwrap();
    let b = parse_with(dir.path(), "box.stl").unwrap();
    assert_eq!(a[0].mass, b[0].mass);
    assert_eq!(a[0].size, b[0].size);
}

/// The object of [`MESH_OBJECT`] with `file`, as the catalogue in use holds it.
fn resolved_with(dir: &Path, file: &str) -> ObjectSpec {
    parse_with(dir, file).unwrap();
    let catalogue = Catalogue::resolve(Some(&dir.join("user.toml"))).unwrap();
    catalogue.find("thing").unwrap().clone()
}

#[test]
fn a_mesh_object_without_rests_gets_them_by_dropping_when_the_catalogue_is_resolved() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "box.obj", &box_obj([0.05, 0.02, 0.03]));
    let parsed = parse_with(dir.path(), "box.obj").unwrap();
    assert!(parsed[0].rests.is_empty(), "parsing runs no physics");
    let object = resolved_with(dir.path(), "box.obj");
    let rests = &object.rests;
    let total: f64 = rests.iter().map(|r| r.weight).sum();
    assert!((total - 1.0).abs() < 1e-9, "{rests:?}");
    assert!(
        rests.windows(2).all(|w| w[0].weight >= w[1].weight),
        "{rests:?}"
    );
    // A box rests on a face: each rest turns a face normal of the box to world up.
    for rest in rests {
        let r = rest.rotation;
        let angle = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let axis = if angle > 0.0 {
            r.map(|c| c / angle)
        } else {
            [1.0, 0.0, 0.0]
        };
        // Rodrigues: the object-frame direction that this rotation sends to +y is R^T y.
        let (s, c) = angle.sin_cos();
        let y = [0.0, 1.0, 0.0];
        let dot = axis[1];
        let cross = [
            axis[1] * y[2] - axis[2] * y[1],
            axis[2] * y[0] - axis[0] * y[2],
            axis[0] * y[1] - axis[1] * y[0],
        ];
        let up: Vec<f64> = (0..3)
            .map(|k| y[k] * c - cross[k] * s + axis[k] * dot * (1.0 - c))
            .collect();
        let largest = up.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            largest > 10f64.to_radians().cos(),
            "{}: up {up:?}",
            rest.name
        );
    }
    // Same file, same rests: the drops are seeded.
    assert_eq!(&resolved_with(dir.path(), "box.obj").rests, rests);
}

#[test]
fn the_worked_example_mug_is_the_generators_and_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/examples/objects");
    let obj = std::fs::read_to_string(dir.join("mug.obj")).unwrap();
    assert_eq!(
        obj,
        mug_obj(16, Some(0.004)),
        "regenerate mug.obj with mug_obj(16, Some(0.004))"
    );
    let objects = Catalogue::load_file(&dir.join("catalogue.toml")).unwrap();
    let mug = objects.iter().find(|o| o.name == "mesh_mug").unwrap();
    assert!(mug.mass > 0.1 && mug.mass < 0.5, "{}", mug.mass);
    assert!(mug.rests.is_empty(), "parsing runs no physics");
    // The world drops it to find its rests.
    let mut env = GraspEnv::with_objects(EnvConfig::default(), vec![mug.clone()]).unwrap();
    let (obs, _) = env.reset(Some(0));
    assert!(obs.mask.iter().any(|&m| m != 0));
}
