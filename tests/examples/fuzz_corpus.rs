//! Writes the seed corpus of the fuzz targets (`tests/fuzz/corpus/<target>/`): one or a few
//! valid inputs per decoder, small, generated from the project's own files and code (never the
//! shared data). `cargo run -p gesticam-tests --example fuzz_corpus -- tests/fuzz/corpus`.

use std::path::{Path, PathBuf};

fn put(dir: &Path, target: &str, name: &str, bytes: &[u8]) {
    let d = dir.join(target);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join(name), bytes).unwrap();
}

fn main() {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or("tests/fuzz/corpus".into()),
    );
    let root = gesticam_tests::workspace_root();
    // skin blobs: one band and four bands
    let uv = gesticam_host::vectors::synthetic_skin_model();
    let mut buf = vec![0u8; gesticam_core::skin::SKIN_BLOB_MAX_BYTES];
    let n = uv.to_postcard(&mut buf).unwrap();
    put(&out, "skin_blob", "one-band", &buf[..n]);
    let banded: Vec<u16> = (0..4u32)
        .flat_map(|k| {
            uv.prob_q16()
                .iter()
                .map(move |&p| (p as u32 * (k + 1) / 4) as u16)
        })
        .collect();
    let m4 = gesticam_core::skin::SkinModel::from_q16(4, &banded).unwrap();
    let n = m4.to_postcard(&mut buf).unwrap();
    put(&out, "skin_blob", "four-bands", &buf[..n]);
    // the bundled rig as the board's blob, and its TOML
    let rig = gesticam_calib::rig_file::load_toml(&root.join("host/config/rig.toml")).unwrap();
    put(
        &out,
        "rig_blob",
        "bundled",
        &gesticam_calib::rig_file::to_blob(&rig).unwrap(),
    );
    // network blobs of the bundled model (camera features), f32 and int16
    let model = root.join("host/config/model");
    for f in ["g01_body.m0.f32.gcnn", "g01_body.m0.q15.gcnn"] {
        put(
            &out,
            "network_blob",
            f,
            &std::fs::read(model.join(f)).unwrap(),
        );
    }
    // a vector file of the committed file's first record
    let gcv = std::fs::read(gesticam_tests::vectors_dir().join("core.gcv")).unwrap();
    let f = gesticam_core::vectors::VectorFile::parse(&gcv).unwrap();
    let r = f.records().next().unwrap();
    put(
        &out,
        "vectors",
        "first-record",
        &gesticam_tests::vector_file(&[(r.group, r.input, r.expected)]),
    );
    // a two-frame 4:2:2 Y4M and a 4:2:0 one
    for (name, cs, chroma) in [("422", "422", 4 * 2), ("420", "420jpeg", 2 * 2)] {
        let mut y = format!("YUV4MPEG2 W8 H4 F30:1 Ip A1:1 C{cs}\n").into_bytes();
        for t in 0..2u8 {
            y.extend_from_slice(b"FRAME\n");
            y.extend((0..32).map(|i| i as u8 * 7 + t));
            y.extend(std::iter::repeat_n(128 + t, 2 * chroma));
        }
        put(&out, "y4m", name, &y);
    }
    // MSRC-12 rows (synthetic: a gap, then a pose) and a tagstream
    let row = |t: u64, v: f32| {
        let mut s = t.to_string();
        for j in 0..80 {
            s.push_str(&format!(
                " {}",
                if v == 0.0 { 0.0 } else { v + j as f32 * 0.01 }
            ));
        }
        s + "\n"
    };
    put(
        &out,
        "msrc12_csv",
        "rows",
        format!("{}{}{}", row(0, 0.0), row(33333, 0.2), row(66666, 0.3)).as_bytes(),
    );
    put(
        &out,
        "tagstream",
        "tags",
        b"XQPCTick;Tag\n1234567;G3 \n2234567;G11\n",
    );
    // a recording
    let mut rec = String::from("gesticam-recording 1\nsubject 11\nfeatures 9\n");
    for k in 0..6 {
        rec.push_str(&format!(
            "f {}\n",
            (0..9)
                .map(|j| format!("{}", 0.1 * (j + k) as f32))
                .collect::<Vec<_>>()
                .join(" ")
        ));
    }
    rec.push_str("f -\ntag 3 G2\n");
    put(&out, "recording", "nine-features", rec.as_bytes());
    // TOML: the commented training configuration, a tracker one, the bundled rig
    put(
        &out,
        "toml_config",
        "train",
        &std::fs::read(root.join("host/config/train.toml")).unwrap(),
    );
    put(&out, "toml_config", "tracker", b"[frontend.track]\nsupport_at_rest = false\nmerge_after_frames = 0\n[locate]\nmin_age = 3\n");
    put(
        &out,
        "toml_config",
        "rig",
        &std::fs::read(root.join("host/config/rig.toml")).unwrap(),
    );
    // OpenCV's stereo calibration YAML and the first views of its corners
    put(
        &out,
        "opencv_yaml",
        "stereo",
        &std::fs::read(gesticam_tests::vectors_dir().join("opencv_stereo_calib.yml")).unwrap(),
    );
    let corners =
        std::fs::read_to_string(gesticam_tests::vectors_dir().join("opencv_corners_left.csv"))
            .unwrap();
    let head: String = corners
        .lines()
        .take(170)
        .map(|l| format!("{l}\n"))
        .collect();
    put(&out, "points_csv", "three-views", head.as_bytes());
    println!(
        "wrote the seed corpus of {} targets to {}",
        gesticam_tests::fuzz::TARGETS.len(),
        out.display()
    );
}
