//! Tests of `check-html` that need no browser: finding Chromium, reading the dumped DOM,
//! judging a screenshot, and a fake `chromium` script for failures and the timeout.

use super::*;

/// Writes an executable shell script `name` with `body` into `dir`.
#[cfg(unix)]
fn script(dir: &Path, name: &str, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt as _;
    let path = dir.join(name);
    std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).expect("write the script");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    path
}

/// An RGBA PNG of `w x h` white pixels with `marks` pixels of distinct greys.
fn png_with(w: u32, h: u32, marks: usize) -> Vec<u8> {
    let mut px = vec![255u8; (w * h * 4) as usize];
    for k in 0..marks {
        px[k * 4..k * 4 + 3].copy_from_slice(&[k as u8, 0, 0]);
    }
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().expect("header");
    writer.write_image_data(&px).expect("data");
    writer.finish().expect("finish");
    out
}

#[cfg(unix)]
#[test]
fn finds_chromium_from_the_variable_the_fixed_path_then_path() {
    let dir = tempfile::tempdir().expect("tmp");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    std::fs::create_dir_all(&a).expect("a");
    std::fs::create_dir_all(&b).expect("b");
    let path_var = std::env::join_paths([&a, &b]).expect("PATH");
    let none = dir.path().join("no-such-chromium");
    // Nothing anywhere.
    let found = find_chromium_in(None, &none, Some(path_var.clone())).expect("ok");
    assert_eq!(found, None);
    // A non-executable file is not a browser.
    std::fs::write(a.join("chromium"), "").expect("plain file");
    assert_eq!(
        find_chromium_in(None, &none, Some(path_var.clone())).expect("ok"),
        None
    );
    // PATH order: `chromium` before `google-chrome`, whichever directory holds it.
    let chrome = script(&a, "google-chrome", "true");
    let chromium = script(&b, "chromium", "true");
    let found = find_chromium_in(None, &none, Some(path_var.clone())).expect("ok");
    assert_eq!(found, Some(chromium.clone()));
    // The fixed path comes before PATH.
    let fixed = script(dir.path(), "fixed-chromium", "true");
    let found = find_chromium_in(None, &fixed, Some(path_var.clone())).expect("ok");
    assert_eq!(found, Some(fixed.clone()));
    // The variable comes first: a path, or a name looked up on PATH.
    let found = find_chromium_in(Some(chrome.clone().into()), &fixed, Some(path_var.clone()));
    assert_eq!(found.expect("ok"), Some(chrome.clone()));
    let found = find_chromium_in(Some("google-chrome".into()), &fixed, Some(path_var.clone()));
    assert_eq!(found.expect("ok"), Some(chrome));
    // An empty variable is unset.
    let found = find_chromium_in(Some("".into()), &none, Some(path_var.clone()));
    assert_eq!(found.expect("ok"), Some(chromium));
    // A variable naming nothing is an error, not a silent skip.
    let e = find_chromium_in(Some(none.clone().into()), &fixed, Some(path_var))
        .expect_err("bad variable")
        .to_string();
    assert_eq!(
        e,
        format!(
            "ORMP_CHROMIUM={} is not an executable file (nor a program on PATH)",
            none.display()
        )
    );
}

#[test]
fn reads_the_image_counts_from_the_body() {
    let dom = "<html><head><title>t</title></head>\
               <body data-images-loaded=\"2\" data-images-total=\"3\"><img></body></html>";
    assert_eq!(images_loaded(dom).expect("counts"), (2, 3));
    let e = images_loaded("<html><body><p>x</p></body></html>")
        .expect_err("no script")
        .to_string();
    assert!(
        e.starts_with("<body> has no data-images-loaded: the report's load script"),
        "{e}"
    );
    let e = images_loaded("").expect_err("empty").to_string();
    assert_eq!(
        e,
        "the dumped DOM has no <body> (did Chromium load the page?)"
    );
    let e = images_loaded("<body data-images-loaded=\"x\" data-images-total=\"1\">")
        .expect_err("not a number")
        .to_string();
    assert_eq!(e, "data-images-loaded=\"x\" is not a count");
}

#[test]
fn judges_a_screenshot_by_size_background_share_and_colours() {
    // 100 x 100 px, 150 marked pixels of 150 greys: 1.5 % off the background, 151 colours.
    let shot = screenshot_stats(&png_with(100, 100, 150)).expect("decode");
    assert_eq!((shot.width, shot.height), (100, 100));
    assert_eq!(shot.background, [255, 255, 255]);
    assert_eq!(shot.distinct_colors, 151);
    assert!((shot.non_background - 0.015).abs() < 1e-12);
    check_screenshot(&shot, (100, 100)).expect("not blank");
    let e = check_screenshot(&shot, WINDOW)
        .expect_err("size")
        .to_string();
    assert_eq!(
        e,
        "the screenshot is 100 x 100 px, not the 1280 x 2400 px window"
    );
    // 0.9 % off the background is blank, and so are 50 colours over 1.5 % of the page.
    let faint = screenshot_stats(&png_with(100, 100, 90)).expect("decode");
    let e = check_screenshot(&faint, (100, 100))
        .expect_err("faint")
        .to_string();
    assert!(
        e.starts_with("the screenshot looks blank: 0.90 % of its pixels"),
        "{e}"
    );
    let flat = ScreenshotStats {
        distinct_colors: 50,
        ..shot
    };
    assert!(check_screenshot(&flat, (100, 100)).is_err());
    let e = screenshot_stats(b"\x89PNG\r\n\x1a\n")
        .expect_err("truncated")
        .to_string();
    assert_eq!(e, "the screenshot is not a PNG");
}

#[test]
fn file_urls_percent_encode_the_path() {
    assert_eq!(
        file_url(Path::new("/tmp/a b/r\u{fc}_1-2~x.html")),
        "file:///tmp/a%20b/r%C3%BC_1-2~x.html"
    );
    assert_eq!(file_url(Path::new("/r#1?.html")), "file:///r%231%3F.html");
}

#[cfg(unix)]
#[test]
fn a_page_with_a_broken_image_fails() {
    let dir = tempfile::tempdir().expect("tmp");
    let report = dir.path().join("r.html");
    std::fs::write(&report, "<html></html>").expect("report");
    // A stand-in for Chromium that "loads" the page with one image of two broken.
    let fake = script(
        dir.path(),
        "fake-chromium",
        "echo '<html><body data-images-loaded=\"1\" data-images-total=\"2\"></body></html>'",
    );
    let e = check_with(&fake, &report, None, Duration::from_secs(20)).expect_err("broken");
    let real = report.canonicalize().expect("canonical");
    assert_eq!(
        e.to_string(),
        format!(
            "only 1 of the 2 images of {} loaded (a broken or missing figure)",
            real.display()
        )
    );
    let zero = script(
        dir.path(),
        "zero",
        "echo '<body data-images-loaded=\"0\" data-images-total=\"0\">'",
    );
    let e = check_with(&zero, &report, None, Duration::from_secs(20)).expect_err("no images");
    assert!(
        e.to_string()
            .ends_with("has no images (data-images-total is 0)"),
        "{e}"
    );
}

#[cfg(unix)]
#[test]
fn a_failing_chromium_is_reported_with_its_output() {
    let dir = tempfile::tempdir().expect("tmp");
    let report = dir.path().join("r.html");
    std::fs::write(&report, "<html></html>").expect("report");
    let fake = script(
        dir.path(),
        "fake-chromium",
        "echo 'cannot open display' >&2; exit 3",
    );
    let e = check_with(&fake, &report, None, Duration::from_secs(20)).expect_err("fails");
    let chain = format!("{e:#}");
    assert_eq!(
        chain,
        "the DOM dump failed: Chromium exited with exit status: 3; its last output:\n  \
         cannot open display"
    );
    let e = check_with(
        &fake,
        &dir.path().join("none.html"),
        None,
        Duration::from_secs(20),
    )
    .expect_err("no report");
    assert!(e.to_string().starts_with("cannot open the report "), "{e}");
}

#[cfg(unix)]
#[test]
fn a_hung_chromium_is_killed_with_its_children() {
    let dir = tempfile::tempdir().expect("tmp");
    let report = dir.path().join("r.html");
    std::fs::write(&report, "<html></html>").expect("report");
    let pid_file = dir.path().join("helper.pid");
    // A stand-in that starts a helper process (as Chromium starts renderers) and hangs.
    let fake = script(
        dir.path(),
        "hung-chromium",
        &format!("sleep 300 &\necho $! > '{}'\nsleep 300", pid_file.display()),
    );
    let start = Instant::now();
    let e = check_with(&fake, &report, None, Duration::from_secs(1)).expect_err("timeout");
    let took = start.elapsed();
    assert_eq!(
        format!("{e:#}"),
        "the DOM dump failed: Chromium did not finish within 1 s and was killed"
    );
    assert!(took < Duration::from_secs(10), "took {took:?}");
    let pid = std::fs::read_to_string(&pid_file).expect("pid file");
    // The helper was in Chromium's process group, so it is gone too (give the kernel a
    // moment to reap it: it is re-parented to init once its parent dies).
    let alive = |pid: &str| {
        Command::new("kill")
            .args(["-0", pid.trim()])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    let deadline = Instant::now() + Duration::from_secs(5);
    while alive(&pid) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        !alive(&pid),
        "the helper process {} outlived the timeout",
        pid.trim()
    );
}
