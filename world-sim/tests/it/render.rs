//! Rendering and MCAP records, checked by decoding the files they produce.

use episode::StepRecord;
use episode::recording;
use episode::render::{
    COVERED, FrameLayout, Outputs, RenderOptions, Scene, StepRange, UNCOVERED, png_path, render,
};
use std::collections::BTreeMap;
use std::path::Path;
use world_sim::Scenario;
use world_sim::serve::{Episode, greedy_record};

fn episode_record(robots: usize, steps: u64, seed: u64) -> Vec<StepRecord> {
    let scenario = Scenario::resolve("paper").unwrap();
    let mut episode = Episode::new(&scenario, robots, seed).unwrap();
    greedy_record(&mut episode, steps).unwrap()
}

/// Decodes a PNG into (width, height, RGB bytes).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Decodes every frame of a GIF as RGB: (width, height, frames).
fn decode_gif(path: &Path) -> (u16, u16, Vec<Vec<u8>>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let palette = decoder.global_palette().unwrap().to_vec();
    let (w, h) = (decoder.width(), decoder.height());
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.width, frame.height), (w, h), "full frames");
        let rgb = frame
            .buffer
            .iter()
            .flat_map(|&i| palette[i as usize * 3..i as usize * 3 + 3].to_vec())
            .collect();
        frames.push(rgb);
    }
    (w, h, frames)
}

fn pixel(rgb: &[u8], width: u32, (x, y): (i32, i32)) -> [u8; 3] {
    let i = (y as usize * width as usize + x as usize) * 3;
    [rgb[i], rgb[i + 1], rgb[i + 2]]
}

/// A covered and an uncovered target of `scene` that no robot marker hides.
fn visible_targets(scene: &Scene) -> (Option<usize>, Option<usize>) {
    let clear = |t: usize| {
        scene
            .robots
            .iter()
            .all(|r| r.distance_squared(scene.targets[t]) > 9)
    };
    let find =
        |covered: bool| (0..scene.targets.len()).find(|&t| scene.covered[t] == covered && clear(t));
    (find(true), find(false))
}

#[test]
fn gif_and_pngs_have_a_frame_per_step_and_targets_in_their_colours() {
    let records = episode_record(6, 12, 3);
    let dir = tempfile::tempdir().unwrap();
    let gif_path = dir.path().join("episode.gif");
    let png_dir = dir.path().join("frames");
    let options = RenderOptions {
        map_px: 540,
        frame_ms: 100,
    };
    let range: StepRange = "2..10".parse().unwrap();
    let rendered = render(
        &records,
        range,
        Outputs {
            gif: Some(&gif_path),
            png_dir: Some(&png_dir),
        },
        options,
        |_, _| {},
    )
    .unwrap();
    assert_eq!(rendered.frames, 8);
    let grid = records[0].world.as_ref().unwrap().geometry().grid;
    let layout = FrameLayout::new(grid, options.map_px);
    assert_eq!(rendered.size, layout.size);

    let (w, h, frames) = decode_gif(&gif_path);
    assert_eq!(frames.len(), 8, "one GIF frame per step of 2..10");
    assert_eq!((u32::from(w), u32::from(h)), layout.size);
    let pngs: Vec<_> = std::fs::read_dir(&png_dir).unwrap().collect();
    assert_eq!(pngs.len(), 8);

    let mut totals = (0, 0);
    let mut checked = (0, 0);
    for record in &records {
        totals.0 += record.covered as u64;
        totals.1 += record.greedy_covered as u64;
        if !range.contains(record.step) {
            continue;
        }
        let scene = Scene::of(record, totals).unwrap();
        let covered = scene.covered.iter().filter(|&&c| c).count();
        assert_eq!(
            covered, record.covered,
            "the picture colours what the record scored"
        );
        let (width, height, rgb) = decode_png(&png_path(&png_dir, record.step));
        assert_eq!((width, height), layout.size);
        let gif_frame = &frames[(record.step - range.first) as usize];
        let (yes, no) = visible_targets(&scene);
        for (target, colour) in [(yes, COVERED), (no, UNCOVERED)] {
            let Some(t) = target else { continue };
            let at = layout.centre(scene.targets[t]);
            let want = [colour.0, colour.1, colour.2];
            assert_eq!(pixel(&rgb, width, at), want, "PNG, step {}", record.step);
            assert_eq!(
                pixel(gif_frame, width, at),
                want,
                "GIF, step {}",
                record.step
            );
            if colour == COVERED {
                checked.0 += 1;
            } else {
                checked.1 += 1;
            }
        }
    }
    assert!(checked.0 >= 4 && checked.1 >= 4, "checked {checked:?}");
}

#[test]
fn a_failed_render_leaves_an_earlier_gif_alone() {
    let mut records = episode_record(4, 5, 1);
    records[3].world = None;
    let dir = tempfile::tempdir().unwrap();
    let gif_path = dir.path().join("episode.gif");
    std::fs::write(&gif_path, "earlier").unwrap();
    let err = render(
        &records,
        StepRange::ALL,
        Outputs {
            gif: Some(&gif_path),
            png_dir: None,
        },
        RenderOptions::default(),
        |_, _| {},
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("step 3 has no world state"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&gif_path).unwrap(), "earlier");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(names.len(), 1, "no temporary file left");
}

#[test]
fn mcap_has_one_channel_per_kind_with_the_record_counts_and_reads_back() {
    let records = episode_record(5, 7, 2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("episode.mcap");
    recording::write_mcap(&records, &path).unwrap();
    let bytes = std::fs::read(&path).unwrap();

    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let stats = summary.stats.as_ref().unwrap();
    let by_topic: BTreeMap<String, u64> = summary
        .channels
        .values()
        .map(|c| {
            let count = stats
                .channel_message_counts
                .get(&c.id)
                .copied()
                .unwrap_or(0);
            (c.topic.clone(), count)
        })
        .filter(|(_, count)| *count > 0)
        .collect();
    let robots: usize = records.iter().map(|r| r.robots.len()).sum();
    assert_eq!(robots, 5 * 7);
    let logs = by_topic.get("/log").copied().unwrap_or(0);
    let mut counted = by_topic.clone();
    counted.remove("/log");
    assert_eq!(
        counted,
        BTreeMap::from([
            ("/coverage".to_owned(), 7),
            ("/latency".to_owned(), 7),
            ("/robot".to_owned(), robots as u64),
            ("/scene".to_owned(), 7),
            ("/step".to_owned(), 7),
            ("/world".to_owned(), 7),
        ])
    );
    assert_eq!(stats.message_count, 7 * 5 + logs + robots as u64);

    // Every JSON message is valid against the JSON Schema its channel carries, and has no
    // key the schema does not name; the Foxglove ones are protobuf (read by
    // tests/python/foxglove_check.py).
    let view = episode::view::channels();
    let mut validators = BTreeMap::<String, jsonschema::Validator>::new();
    let mut seen = BTreeMap::<String, u64>::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let channel = &message.channel;
        *seen.entry(channel.topic.clone()).or_default() += 1;
        let schema = channel.schema.as_ref().unwrap();
        if channel.message_encoding == "protobuf" {
            assert_eq!(schema.encoding, "protobuf");
            assert!(schema.name.starts_with("foxglove."), "{}", schema.name);
            continue;
        }
        assert_eq!(channel.message_encoding, "json");
        assert_eq!(schema.encoding, "jsonschema");
        let schema: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        let schema_name = recording::CHANNELS
            .iter()
            .find(|c| c.topic == channel.topic)
            .map(|c| c.schema_name)
            .or_else(|| {
                view.iter()
                    .find(|c| c.topic == channel.topic)
                    .map(|c| c.schema.name.as_str())
            })
            .unwrap();
        assert_eq!(schema["title"], schema_name);
        let properties = schema["properties"].as_object().unwrap();
        let value: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
        let validator = validators
            .entry(channel.topic.clone())
            .or_insert_with(|| jsonschema::validator_for(&schema).unwrap());
        if let Err(e) = validator.validate(&value) {
            panic!("{} message {value} is not valid: {e}", channel.topic);
        }
        let object = value.as_object().unwrap();
        for key in object.keys() {
            assert!(
                properties.contains_key(key),
                "{} has `{key}` outside its schema",
                channel.topic
            );
        }
        for key in schema["required"].as_array().unwrap() {
            assert!(
                object.contains_key(key.as_str().unwrap()),
                "{} lacks {key}",
                channel.topic
            );
        }
    }
    assert_eq!(seen, by_topic);
    assert_eq!(validators.len(), 5, "every JSON channel validated");

    assert_eq!(recording::read(&path).unwrap(), records);
}

#[test]
fn a_record_reads_back_from_json_lines_too() {
    let records = episode_record(3, 4, 5);
    let text: String = records
        .iter()
        .map(|r| serde_json::to_string(r).unwrap() + "\n")
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.jsonl");
    std::fs::write(&path, text).unwrap();
    let back = recording::read(&path).unwrap();
    assert_eq!(back, records);
    assert!(back.iter().all(|r| r.world.is_some() && r.time_unix_ns > 0));
}

#[test]
fn every_line_of_a_record_is_valid_against_the_line_schema() {
    let records = episode_record(4, 3, 7);
    let line = recording::schemas()
        .into_iter()
        .find(|d| d.file_name == "record.schema.json")
        .unwrap();
    let validator = jsonschema::validator_for(line.schema.as_value()).unwrap();
    for r in &records {
        let value = serde_json::to_value(r).unwrap();
        if let Err(e) = validator.validate(&value) {
            panic!("step {} is not valid: {e}", r.step);
        }
    }
}
