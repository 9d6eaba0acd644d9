//! `arap animate`: key frames equal `arap deform`, and the GIF is right.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::Path;

mod common;

use common::{arap, assets, deform, obj_vertices, ok, temp_dir};

fn vertices(path: &Path) -> Vec<[f64; 2]> {
    obj_vertices(&std::fs::read_to_string(path).unwrap())
}

fn handles_json(vertices: &[u32], positions: &[[f64; 2]]) -> String {
    let entries: Vec<String> = vertices
        .iter()
        .zip(positions)
        .map(|(v, p)| format!("{{\"vertex\": {v}, \"position\": [{}, {}]}}", p[0], p[1]))
        .collect();
    format!("[{}]", entries.join(", "))
}

#[test]
fn key_frames_match_deform_and_the_gif_has_every_frame() {
    let dir = temp_dir("animate");
    let picture = assets().join("character.png");
    let mesh = dir.join("character.obj");
    let out = arap(&["mesh-image", picture.to_str().unwrap(), "--density", "24", "-o", mesh.to_str().unwrap()]);
    ok(&out);

    // Three handles: the lowest, the highest and the rightmost vertex.
    let rest = vertices(&mesh);
    let pick = |key: &dyn Fn(&[f64; 2]) -> f64| {
        (0..rest.len()).max_by(|&a, &b| key(&rest[a]).total_cmp(&key(&rest[b]))).unwrap() as u32
    };
    let handles = [pick(&|p| -p[1]), pick(&|p| p[1]), pick(&|p| p[0])];
    let at = |h: u32, dx: f64, dy: f64| [rest[h as usize][0] + dx, rest[h as usize][1] + dy];
    let keys: Vec<(f64, Vec<[f64; 2]>)> = vec![
        (0.0, vec![at(handles[0], 0.0, 0.0), at(handles[1], 0.0, 0.0), at(handles[2], 0.0, 0.0)]),
        (0.5, vec![at(handles[0], 0.0, 0.0), at(handles[1], -60.0, -20.0), at(handles[2], 40.0, 80.0)]),
        (1.0, vec![at(handles[0], 10.0, 0.0), at(handles[1], 50.0, -10.0), at(handles[2], -20.0, 30.0)]),
    ];
    let json = format!(
        "{{\"keyframes\": [{}]}}",
        keys.iter()
            .map(|(t, p)| format!("{{\"time\": {t}, \"handles\": {}}}", handles_json(&handles, p)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let keys_path = dir.join("keys.json");
    std::fs::write(&keys_path, json).unwrap();

    let frames = dir.join("frames");
    let gif = dir.join("wave.gif");
    let out = arap(&[
        "animate",
        mesh.to_str().unwrap(),
        "--keyframes",
        keys_path.to_str().unwrap(),
        "--fps",
        "10",
        "-o",
        frames.to_str().unwrap(),
        "--texture",
        picture.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
    ]);
    ok(&out);

    // 0 to 1 s at 10 fps: 11 frames, the keys at frames 0, 5 and 10.
    for (k, (_, positions)) in [0, 5, 10].iter().zip(&keys) {
        let handles_path = dir.join(format!("key{k}.json"));
        std::fs::write(&handles_path, format!("{{\"handles\": {}}}", handles_json(&handles, positions))).unwrap();
        let deformed = dir.join(format!("key{k}.obj"));
        let out = deform(&mesh, &handles_path, &deformed, &[]);
        ok(&out);
        let (a, b) = (vertices(&deformed), vertices(&frames.join(format!("frame_{k:04}.obj"))));
        let error = a.iter().zip(&b).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).fold(0.0, f64::max);
        assert!(error < 1e-6, "frame {k}: {error}");
    }
    assert!(frames.join("frame_0010.obj").exists() && !frames.join("frame_0011.obj").exists());
    assert!(frames.join("frame_0007.png").exists());

    let texture = image::open(&picture).unwrap();
    let decoder =
        image::codecs::gif::GifDecoder::new(std::io::BufReader::new(std::fs::File::open(&gif).unwrap())).unwrap();
    let gif_frames = image::AnimationDecoder::into_frames(decoder).collect_frames().unwrap();
    assert_eq!(gif_frames.len(), 11);
    for frame in &gif_frames {
        assert_eq!(frame.buffer().dimensions(), (texture.width(), texture.height()));
    }
    // The middle frame really differs from the first.
    let (first, middle) = (gif_frames[0].buffer(), gif_frames[5].buffer());
    let changed = first.pixels().zip(middle.pixels()).filter(|(a, b)| a != b).count();
    assert!(changed > 1000, "{changed} pixels changed");
}

#[test]
fn bad_animations_give_one_line_errors() {
    let dir = temp_dir("animate-bad");
    let mesh = assets().join("bar.obj");
    let cases = [
        (r#"{"keyframes": []}"#, "no key frames"),
        (r#"{"keyframes": [{"time": 0, "handles": [{"vertex": 99999, "position": [0, 0]}]}]}"#, "vertex 99999"),
        ("not json", "key frames JSON"),
    ];
    for (json, expected) in cases {
        let keys = dir.join("keys.json");
        std::fs::write(&keys, json).unwrap();
        let out = arap(&[
            "animate",
            mesh.to_str().unwrap(),
            "--keyframes",
            keys.to_str().unwrap(),
            "-o",
            dir.join("f").to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(expected) && stderr.contains("keys.json") && stderr.lines().count() == 1, "{stderr}");
    }
    let keys = dir.join("keys.json");
    std::fs::write(&keys, r#"{"keyframes": [{"time": 0, "handles": []}]}"#).unwrap();
    let out = arap(&[
        "animate",
        mesh.to_str().unwrap(),
        "--keyframes",
        keys.to_str().unwrap(),
        "-o",
        dir.join("f").to_str().unwrap(),
        "--gif",
        dir.join("x.gif").to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--gif needs --texture"));
}

/// Runs `arap animate assets/bar.obj` with `keys` (JSON) at `fps`, and `extra` arguments.
fn animate_bar(dir: &Path, name: &str, keys: &str, fps: &str, extra: &[&str]) -> std::process::Output {
    let keys_path = dir.join(format!("{name}.json"));
    std::fs::write(&keys_path, keys).unwrap();
    let mesh = assets().join("bar.obj");
    let frames = dir.join(name);
    let mut args = vec![
        "animate",
        mesh.to_str().unwrap(),
        "--keyframes",
        keys_path.to_str().unwrap(),
        "--fps",
        fps,
        "-o",
        frames.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    arap(&args)
}

/// The bar's left end (vertices 0 and 264) rises by 1 in half a second and
/// holds until 2 s; the bottom-right corner (vertex 32) is keyed still, and
/// follows the lower left pin when `follow` is given.
fn bar_keys(follow: &str) -> String {
    let key = |t: f64, lift: f64| {
        format!(
            r#"{{"time": {t}, "handles": [{{"vertex": 0, "position": [0, {lift}]}},
                {{"vertex": 264, "position": [0, {}]}}, {{"vertex": 32, "position": [4, 0]}}]}}"#,
            1.0 + lift
        )
    };
    format!(r#"{{"keyframes": [{}, {}, {}] {follow}}}"#, key(0.0, 0.0), key(0.5, 1.0), key(2.0, 1.0))
}

#[test]
fn follow_through_reaches_the_frames_and_the_gltf() {
    let dir = temp_dir("animate-follow");
    // Straight lines, so that the leader stops at 0.5 s.
    ok(&animate_bar(&dir, "plain", &bar_keys(""), "10", &["--linear"]));
    let glb = dir.join("follow.glb");
    let follow = r#", "follow": [{"handle": 2, "leader": 0, "delay": 0.3}]"#;
    ok(&animate_bar(&dir, "follow", &bar_keys(follow), "10", &["--linear", "--gltf", glb.to_str().unwrap()]));
    let frame =
        |name: &str, k: usize| std::fs::read_to_string(dir.join(name).join(format!("frame_{k:04}.obj"))).unwrap();
    // Until the delay has passed the follower has not moved: the same frames as without it.
    for k in 0..=2 {
        assert_eq!(frame("plain", k), frame("follow", k), "frame {k}");
    }
    let corner = |name: &str, k: usize| obj_vertices(&frame(name, k))[32];
    assert!((corner("plain", 20)[1]).abs() < 1e-4, "without follow the corner stays: {:?}", corner("plain", 20));
    let settled = corner("follow", 20);
    assert!((settled[0] - 4.0).abs() < 0.01 && (settled[1] - 1.0).abs() < 0.01, "settled at {settled:?}");
    assert!(corner("follow", 6)[1] < 0.9, "lags its leader at 0.6 s: {:?}", corner("follow", 6));

    let bytes = std::fs::read(&glb).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, bytes.len());
}

#[test]
fn bad_follow_and_gltf_arguments_give_one_line_errors() {
    let dir = temp_dir("animate-gltf-bad");
    let glb = dir.join("out.glb");
    let one_line = |out: &std::process::Output, names: &str, expected: &str| {
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(expected) && stderr.contains(names) && stderr.lines().count() == 1, "{stderr}");
    };
    let follow = |f: &str| bar_keys(&format!(r#", "follow": [{f}]"#));
    let cases = [
        (follow(r#"{"handle": 2, "leader": 2}"#), "cannot follow itself"),
        (follow(r#"{"handle": 7, "leader": 0}"#), "handle 7 does not exist"),
        (follow(r#"{"handle": 2, "leader": 0}, {"handle": 0, "leader": 2}"#), "circle"),
        (follow(r#"{"handle": 2, "leader": 0, "delay": -1}"#), "delay -1"),
        (follow(r#"{"handle": 2, "leader": 0, "damping": 0}"#), "damping 0"),
    ];
    for (keys, expected) in &cases {
        one_line(&animate_bar(&dir, "keys", keys, "10", &[]), "keys.json", expected);
    }
    let nowhere = dir.join("missing-folder").join("out.glb");
    one_line(&animate_bar(&dir, "keys", &bar_keys(""), "10", &["--gltf", nowhere.to_str().unwrap()]), "out.glb", "");
    one_line(&animate_bar(&dir, "keys", &bar_keys(""), "5000", &["--gltf", glb.to_str().unwrap()]), "out.glb", "fps");
}

/// The frames of a binary glTF written by `--gltf`: the rest positions plus
/// the morph target that the weights sampler switches on at each frame.
fn gltf_frames(bytes: &[u8]) -> Vec<Vec<[f64; 2]>> {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin = &bytes[20 + json_len + 8..];
    let floats = |accessor: &serde_json::Value| -> Vec<f32> {
        let a = &json["accessors"][accessor.as_u64().unwrap() as usize];
        let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let start = (view["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0)) as usize;
        let width = if a["type"] == "VEC3" { 3 } else { 1 };
        let count = a["count"].as_u64().unwrap() as usize * width;
        (0..count).map(|i| f32::from_le_bytes(bin[start + 4 * i..start + 4 * i + 4].try_into().unwrap())).collect()
    };
    let primitive = &json["meshes"][0]["primitives"][0];
    let rest = floats(&primitive["attributes"]["POSITION"]);
    let targets: Vec<Vec<f32>> =
        primitive["targets"].as_array().unwrap().iter().map(|t| floats(&t["POSITION"])).collect();
    let weights = floats(&json["animations"][0]["samplers"][0]["output"]);
    weights
        .chunks(targets.len())
        .map(|w| {
            let on = w.iter().position(|&x| x == 1.0).unwrap();
            rest.chunks(3)
                .zip(targets[on].chunks(3))
                .map(|(p, d)| [f64::from(p[0] + d[0]), f64::from(p[1] + d[1])])
                .collect()
        })
        .collect()
}

#[test]
fn an_advanced_pin_keyed_to_turn_turns_the_mesh_around_it_in_every_export() {
    let dir = temp_dir("animate-turn");
    // The bar (4 x 1, 32 x 8 squares, vertex r * 33 + c): an advanced pin at
    // the middle of the left end turns 0 -> 1 rad in a second, a position pin
    // holds the middle of the right end.
    let (pin, stride) = (4 * 33, 33);
    let key = |t: f64, rotation: f64| {
        format!(
            r#"{{"time": {t}, "handles": [{{"vertex": {pin}, "kind": "advanced", "position": [0, 0.5], "rotation": {rotation}}},
                {{"vertex": {}, "position": [4, 0.5]}}]}}"#,
            pin + 32
        )
    };
    let keys = |mode: &str| format!(r#"{{{mode} "keyframes": [{}, {}]}}"#, key(0.0, 0.0), key(1.0, 1.0));
    let glb = dir.join("turn.glb");
    ok(&animate_bar(&dir, "turn", &keys(""), "4", &["--gltf", glb.to_str().unwrap()]));
    let frame = |name: &str, k: usize| vertices(&dir.join(name).join(format!("frame_{k:04}.obj")));
    let rest = frame("turn", 0);
    // Two keys: both Catmull-Rom tangents are 1 rad/s, so the middle frame (0.5 s) is at 0.5 rad.
    let middle = frame("turn", 2);
    let neighbours = [pin + 1, pin - stride, pin + stride, pin - stride + 1, pin + stride + 1];
    let angle = |p: &[[f64; 2]], v: usize| (p[v][1] - p[pin][1]).atan2(p[v][0] - p[pin][0]);
    let turns: Vec<f64> = neighbours
        .iter()
        .map(|&v| {
            let d = angle(&middle, v) - angle(&rest, v);
            (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        })
        .collect();
    let mean = turns.iter().sum::<f64>() / turns.len() as f64;
    assert!((mean - 0.5).abs() < 0.03, "edges around the pin turned by {turns:?}");
    let last = frame("turn", 4);
    let end_turn = angle(&last, pin + 1) - angle(&rest, pin + 1);
    assert!((end_turn - 1.0).abs() < 0.1, "at the last key: {end_turn}");
    assert!(middle[pin].iter().zip([0.0, 0.5]).all(|(a, b)| (a - b).abs() < 1e-5), "the pin holds {:?}", middle[pin]);

    // The glTF has the same frames as the OBJ files.
    let gltf = gltf_frames(&std::fs::read(&glb).unwrap());
    assert_eq!(gltf.len(), 5);
    for (k, poses) in gltf.iter().enumerate() {
        let obj = frame("turn", k);
        let error = obj.iter().zip(poses).map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1])).fold(0.0, f64::max);
        assert!(error < 1e-5, "frame {k}: {error}");
    }

    // The file's mode is used, and `--mode` overrides it.
    ok(&animate_bar(&dir, "rigid", &keys(r#""mode": "rigid","#), "4", &[]));
    ok(&animate_bar(&dir, "normal", &keys(r#""mode": "rigid","#), "4", &["--mode", "normal"]));
    assert_ne!(frame("rigid", 2), middle);
    assert_eq!(frame("normal", 2), middle);
}
