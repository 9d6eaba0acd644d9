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
