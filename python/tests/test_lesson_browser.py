"""The lesson in a real headless Chromium (Debian's `chromium`, driven by Playwright).

Opens the served lesson (`hyperstat serve`) and the static export (`hyperstat lesson --out`),
operates every control with the keyboard or the mouse, reads the numbers off the page and
compares them with the command line's JSON for the same input (`hyperstat loop G --json -`,
`hyperstat analyze --json -`). Every test also checks that no request left this machine and
that the console logged no error. One screenshot a page and mode goes to
`target/lesson-screenshots/` (kept by CI, never compared).

Needs /usr/bin/chromium (or the path in HYPERSTAT_CHROMIUM); `test.sh` installs Debian's
`chromium` when it is missing and apt-get can be used. Without it every browser test fails
with one line saying so (nothing is skipped).
"""

import json
import os
import pathlib
import re
import socket
import subprocess
import urllib.parse

import pytest

from playwright.sync_api import sync_playwright

CHROMIUM = os.environ.get("HYPERSTAT_CHROMIUM", "/usr/bin/chromium")

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHOTS = ROOT / "target" / "lesson-screenshots"


def run_json(cli, *args):
    out = subprocess.run([cli, *args, "--json", "-", "-q"] if args[0] == "analyze" else [cli, *args, "--json", "-"],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)


@pytest.fixture(scope="module")
def server(cli):
    p = subprocess.Popen([cli, "serve", "--port", "0", str(ROOT / "fixtures" / "ring4.json")],
                         stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    m = re.search(r"http://([\d.]+):(\d+)/", line)
    assert m, line
    yield f"http://{m.group(1)}:{m.group(2)}/"
    p.terminate()
    p.wait(timeout=10)


@pytest.fixture(scope="module")
def export(cli, tmp_path_factory):
    d = tmp_path_factory.mktemp("lesson")
    subprocess.run([cli, "lesson", "--out", str(d)], check=True, capture_output=True)
    return (d / "index.html").as_uri()


@pytest.fixture(scope="module")
def browser():
    if not os.access(CHROMIUM, os.X_OK):
        pytest.fail(f"{CHROMIUM} is missing: install Debian's chromium (apt-get install chromium; test.sh does)",
                    pytrace=False)
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


class Watched:
    """A page whose console errors and requests are recorded."""

    def __init__(self, page, allowed_errors=()):
        self.page = page
        self.errors = []
        self.requests = []
        self.allowed = allowed_errors
        page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        page.on("pageerror", lambda e: self.errors.append(str(e)))
        page.on("request", lambda r: self.requests.append(r.url))

    def check(self):
        for u in self.requests:
            p = urllib.parse.urlparse(u)
            assert p.scheme in ("file", "data") or p.hostname in ("127.0.0.1", "localhost"), f"request left localhost: {u}"
        bad = [e for e in self.errors if not any(a in e for a in self.allowed)]
        assert not bad, f"console errors: {bad}"


@pytest.fixture(params=["served", "static"])
def lesson(request, browser):
    url = request.getfixturevalue("server" if request.param == "served" else "export")
    ctx = browser.new_context(viewport={"width": 1600, "height": 1100}, bypass_csp=True)
    page = ctx.new_page()
    w = Watched(page, allowed_errors=getattr(request, "allowed", ()))
    page.goto(url)
    page.wait_for_selector("body[data-ready=yes]", timeout=60000)
    w.mode = request.param
    yield w
    w.check()
    ctx.close()


def text(page, sel):
    return page.inner_text(sel).strip()


def set_range(page, sel, value):
    """Move a range input to `value` with the keyboard (Home, then ArrowRight)."""
    page.focus(sel)
    page.keyboard.press("Home")
    lo = int(page.get_attribute(sel, "min"))
    for _ in range(value - lo):
        page.keyboard.press("ArrowRight")


def shot(page, mode, name):
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / f"{mode}-{name}.png"), full_page=True)


def test_gears_page_shows_the_clis_matrix_det_and_null_vector(lesson, cli):
    page = lesson.page
    for g in (3, 4, 7, 16):
        set_range(page, "#g", g)
        page.wait_for_function(f"document.getElementById('g-out').textContent == '{g}'")
        page.wait_for_function(f"document.querySelectorAll('#matrix tr').length == {g}")
        want = run_json(cli, "loop", str(g))
        assert text(page, "#det") == want["det"]
        assert int(text(page, "#rank")) == want["rank"]
        cells = page.eval_on_selector_all("#matrix td", "ts => ts.map(t => [+t.dataset.i, +t.dataset.j, +t.textContent])")
        assert len(cells) == g * g
        for i, j, v in cells:
            assert v == want["matrix"][i][j], (g, i, j)
        null = text(page, "#null")
        if want["null_space"]:
            assert null == "(" + ", ".join(str(v) for v in want["null_space"]) + ")"
        else:
            assert null.startswith("none")
        page.focus("#turn")
        page.keyboard.press("Enter")
        page.wait_for_function("document.getElementById('turn-status').textContent.length > 0", timeout=10000)
        status = text(page, "#turn-status")
        if g % 2 == 0:
            assert status.startswith("turns")
        else:
            assert status.startswith("jams")
            mark = page.get_attribute("#frustrated-mark", "data-contact")
            assert int(mark) == want["frustrated_contact"] == g - 1
        if g == 7:
            shot(page, lesson.mode, "1-gears")


def read_forces(page, g):
    return [text(page, f"#f-{n}") for n in range(g)]


def test_loads_page_shows_the_clis_exact_forces_alpha_and_beta(lesson, cli):
    page = lesson.page
    page.click("#tab-loads")
    # Odd ring, load set 2.
    set_range(page, "#loads-g", 5)
    page.select_option("#seed", "2")
    page.wait_for_function("document.querySelectorAll('#forces td').length == 5")
    want = run_json(cli, "loop", "5", "--seed", "2")
    page.wait_for_function(f"document.getElementById('alpha').textContent == '{want['alpha']}'")
    assert read_forces(page, 5) == want["f_t"]
    assert text(page, "#halfsum") == want["half_sum_of_loads"]
    assert text(page, "#beta") == want["beta"]
    # Even ring: β from the slider (0 → 3 by keyboard).
    set_range(page, "#loads-g", 6)
    page.focus("#beta-slider")
    page.keyboard.press("Home")
    for _ in range(15):
        page.keyboard.press("ArrowRight")
    page.wait_for_function("document.getElementById('beta').textContent == '3'")
    want = run_json(cli, "loop", "6", "--seed", "2", "--beta", "3")
    page.wait_for_function(f"document.querySelectorAll('#forces td').length == 6")
    assert read_forces(page, 6) == want["f_t"]
    assert text(page, "#alpha") == want["alpha"] == want["half_sum_of_loads"]
    assert text(page, "#altsum") == want["alternating_sum_of_loads"] == "0"
    shot(page, lesson.mode, "2-loads")
    # Unbalanced: the condition fails, no forces; the loads on the page are the CLI's input.
    page.check("#unbalance")
    page.wait_for_function("document.getElementById('solvable').textContent.startsWith('fails')")
    loads = [page.input_value(f"#e-{n}") for n in range(6)]
    want = run_json(cli, "loop", "6", "--loads", ",".join(loads))
    assert want["solvable"] is False
    assert text(page, "#altsum") == want["alternating_sum_of_loads"] != "0"
    assert page.eval_on_selector_all("#forces td", "ts => ts.length") == 0
    page.uncheck("#unbalance")
    # Typed loads: any rationals, solved by the server (served) or by the exported operator
    # (static; test_typed_loads_give_the_clis_forces_in_both_modes checks more).
    page.wait_for_function("document.getElementById('solvable').textContent.startsWith('holds')")
    page.fill("#e-0", "7/3")
    page.press("#e-0", "Enter")
    page.wait_for_function("document.getElementById('e-0').value == '7/3'")
    loads = [page.input_value(f"#e-{n}") for n in range(6)]
    want = run_json(cli, "loop", "6", "--loads", ",".join(loads))
    page.wait_for_function(f"document.getElementById('altsum').textContent == '{want['alternating_sum_of_loads']}'")
    assert want["solvable"] is False


@pytest.fixture(params=["served", "static"])
def typing_page(request, browser):
    """A fresh page of either mode; the served page's 400 for a bad load is an allowed console error."""
    url = request.getfixturevalue("server" if request.param == "served" else "export")
    ctx = browser.new_context(viewport={"width": 1600, "height": 1100}, bypass_csp=True)
    page = ctx.new_page()
    w = Watched(page, allowed_errors=("400 (Bad Request)",))
    page.goto(url)
    page.wait_for_selector("body[data-ready=yes]", timeout=60000)
    w.mode = request.param
    yield w
    w.check()
    ctx.close()


def type_loads(page, values):
    """Type each load and press Enter; the page answers and redraws the inputs (as rationals in
    lowest terms), so wait for the new input before typing the next."""
    for n, v in enumerate(values):
        page.eval_on_selector(f"#e-{n}", "e => { e.dataset.stale = '1'; }")
        page.fill(f"#e-{n}", v)
        page.press(f"#e-{n}", "Enter")
        page.wait_for_function(f"document.getElementById('e-{n}').dataset.stale === undefined")


def loads_on_page(page, g):
    return {
        "loads": [page.input_value(f"#e-{n}") for n in range(g)],
        "f_t": [text(page, f"#f-{n}") for n in range(g)] if page.query_selector("#f-0") else [],
        "alpha": text(page, "#alpha"),
        "beta": text(page, "#beta"),
        "half_sum_of_loads": text(page, "#halfsum"),
        "alternating_sum_of_loads": text(page, "#altsum"),
        "solvable": text(page, "#solvable"),
    }


def assert_page_shows(page, want):
    """The page's loads page shows the CLI's answer `want` (`hyperstat loop G --json -`)."""
    g = want["g"]
    # The answer is drawn once its condition is: wait for the last field written.
    page.wait_for_function(f"document.getElementById('halfsum').textContent == {json.dumps(want['half_sum_of_loads'])}"
                           f" && document.getElementById('altsum').textContent == {json.dumps(want['alternating_sum_of_loads'])}")
    shown = loads_on_page(page, g)
    assert shown["loads"] == want["loads"]
    if want["solvable"]:
        assert shown["f_t"] == want["f_t"]
        assert shown["alpha"] == want["alpha"] == want["half_sum_of_loads"]
        assert shown["beta"] == want["beta"]
        assert shown["solvable"].startswith("holds" if g % 2 == 0 else "odd ring")
    else:
        assert shown["f_t"] == []
        assert shown["solvable"] == "fails: no solution"
        assert shown["alpha"] == shown["beta"] == "— (no solution)"


def test_typed_loads_give_the_clis_forces_in_both_modes(typing_page, cli):
    """Typed rationals (3, -1/2, 0.25): the static copy applies the exported exact operator, the
    server solves the request; both must show what `hyperstat loop G --loads … --json -` says."""
    page = typing_page.page
    page.click("#tab-loads")
    note = text(page, "#load-note")
    if typing_page.mode == "static":
        assert "precomputed exact operator" in note and "`hyperstat serve` solves each request" in note
        assert "no file readers" in text(page, "#upload-label")
    # Odd ring: the unique solution.
    set_range(page, "#loads-g", 7)
    page.wait_for_function("document.querySelectorAll('#forces td').length == 7")
    odd = ["3", "-1/2", "0.25", "7/3", "-4", "5/6", "-1.5"]
    type_loads(page, odd)
    want = run_json(cli, "loop", "7", "--loads", ",".join(odd))
    assert want["loads"][2] == "1/4" and want["solvable"]
    assert_page_shows(page, want)
    # Even ring, balanced (Σ (−1)ⁿ e_n = 0: e_5 = e_0 − e_1 + e_2 − e_3 + e_4), β = −5 from the
    # slider (set before typing: typed loads keep the slider's β, as served).
    set_range(page, "#loads-g", 6)
    page.wait_for_function("document.querySelectorAll('#forces td').length == 6")
    set_range(page, "#beta-slider", -5)
    page.wait_for_function("document.getElementById('beta').textContent == '-5'")
    even = ["1/3", "2", "-0.5", "4", "5/2", "-11/3"]
    type_loads(page, even)
    want = run_json(cli, "loop", "6", "--loads", ",".join(even), "--beta", "-5")
    assert want["solvable"] and want["beta"] == "-5" and want["alternating_sum_of_loads"] == "0"
    assert_page_shows(page, want)
    shot(page, typing_page.mode, "2-loads-typed")
    # Unbalanced: e_0 = 1 breaks the condition, no solution.
    unbalanced = ["1"] + even[1:]
    type_loads(page, unbalanced[:1])
    want = run_json(cli, "loop", "6", "--loads", ",".join(unbalanced), "--beta", "-5")
    assert want["solvable"] is False and want["alternating_sum_of_loads"] == "2/3"
    assert_page_shows(page, want)
    # A bad value: the CLI's one-line error, on the page.
    page.fill("#e-2", "1/0")
    page.press("#e-2", "Enter")
    page.wait_for_function("document.getElementById('error').textContent.length > 0")
    bad = ["1", "2", "1/0", "4", "5/2", "-11/3"]
    err = subprocess.run([cli, "loop", "6", "--loads", ",".join(bad)], capture_output=True, text=True)
    assert err.returncode == 2
    shown = text(page, "#error")
    assert shown == err.stderr.strip().removeprefix("hyperstat: error: ") and "\n" not in shown
    # Corrected: the error goes and the forces come back.
    page.fill("#e-2", "-0.5")
    page.press("#e-2", "Enter")
    page.wait_for_function("document.getElementById('error').textContent == ''")


def euler_on_page(page):
    return {k: int(text(page, "#" + i)) for k, i in [("k", "k"), ("g", "eg"), ("lambda", "lambda"), ("epsilon", "eps")]}


def test_packing_page_shows_the_clis_euler_count_and_certified_rank(lesson, cli):
    page = lesson.page
    page.click("#tab-packing")
    want = run_json(cli, "analyze")
    page.wait_for_function("document.getElementById('k').textContent.length > 0")
    assert euler_on_page(page) == {k: want["euler"][k] for k in ("k", "g", "lambda", "epsilon")}
    assert int(text(page, "#odd")) == want["loops"]["odd"]
    assert int(text(page, "#even")) == want["loops"]["even"]
    assert text(page, "#euler-holds") == "holds"
    g, k = want["euler"]["g"], want["euler"]["k"]
    # Rows: +1, +100, then until square.
    page.click("#rows-plus1")
    page.wait_for_function(f"document.getElementById('rank-rows').textContent == '{g + 1}'")
    assert int(text(page, "#rank-value")) == g + 1
    page.click("#rows-plus100")
    page.wait_for_function(f"document.getElementById('rank-rows').textContent == '{g + 101}'")
    page.focus("#rows-all")
    page.keyboard.press("Enter")
    page.wait_for_function(f"document.getElementById('rank-rows').textContent == '{k}'")
    aug = want["theorems"]["augmented_rank"]
    assert int(text(page, "#rank-value")) == aug["rank"] == k
    assert int(text(page, "#rank-cols")) == aug["cols"]
    assert text(page, "#rank-square") == "square, full rank"
    # A face by click: its grains and G; by keyboard: the next one.
    poly = page.locator("#packing-svg polygon.odd").first
    i = int(poly.get_attribute("data-loop"))
    poly.click()
    page.wait_for_function(f"document.getElementById('face').value == '{i}'")
    grains = text(page, "#face-grains").split(", ")
    assert int(text(page, "#face-g")) == len(grains)
    assert int(text(page, "#face-g")) % 2 == 1
    assert "α" in text(page, "#face-row")
    page.wait_for_function("document.getElementById('face-sums') !== null", timeout=30000)
    page.click("#face-next")
    page.wait_for_function(f"document.getElementById('face').value == '{i + 1}'")
    shot(page, lesson.mode, "3-packing")
    # Another scene: the 200-grain fixture.
    page.select_option("#scene", "dense-200")
    want = run_json(cli, "analyze", str(ROOT / "fixtures" / "dense-200.json"))
    page.wait_for_function(f"document.getElementById('eg').textContent == '{want['euler']['g']}'")
    assert euler_on_page(page) == {k: want["euler"][k] for k in ("k", "g", "lambda", "epsilon")}


def test_friction_page_shows_the_clis_cone_verdict_and_mu_min(lesson, cli):
    page = lesson.page
    page.click("#tab-friction")
    for step, mu in ((10, "0.50"), (4, "0.20")):
        set_range(page, "#mu", step)
        page.wait_for_function(f"document.getElementById('mu-out').textContent == '{mu}'")
        want = run_json(cli, "analyze", "--mu", mu)["forces"]
        page.wait_for_function(f"document.getElementById('verdict').textContent == '{want['feasible']}'", timeout=60000)
        if want["at_cone_edge"] is not None:
            page.wait_for_function(f"document.getElementById('at-edge').textContent == '{want['at_cone_edge']}'")
            assert page.eval_on_selector_all("#cone-svg line.edge", "e => e.length") == want["at_cone_edge"]
        else:
            assert text(page, "#at-edge") == "—"
        if mu == "0.50":
            shot(page, lesson.mode, "4-friction")
    mm = run_json(cli, "analyze", "--mu", "0.5", "--mu-min")["forces"]["mu_min"]["mu_min"]
    page.wait_for_function("document.getElementById('mu-min').textContent != ''", timeout=60000)
    assert float(text(page, "#mu-min")) == pytest.approx(mm, rel=1e-5)


@pytest.fixture
def served_page(browser, server):
    ctx = browser.new_context(viewport={"width": 1600, "height": 1100}, bypass_csp=True)
    page = ctx.new_page()
    # The bad upload's 400 is the one error the console may log.
    w = Watched(page, allowed_errors=("400 (Bad Request)",))
    page.goto(server)
    page.wait_for_selector("body[data-ready=yes]", timeout=60000)
    yield w
    w.check()
    ctx.close()


def test_a_bad_upload_shows_the_readers_one_line_error_and_a_good_one_is_analysed(served_page, cli):
    page = served_page.page
    page.click("#tab-packing")
    bad = ROOT / "fixtures" / "bad" / "invalid-json.json"
    page.set_input_files("#upload", str(bad))
    page.wait_for_function("document.getElementById('upload-error').textContent.length > 0")
    shown = text(page, "#upload-error")
    cli_err = subprocess.run([cli, "analyze", str(bad)], capture_output=True, text=True)
    assert cli_err.returncode == 2
    want = cli_err.stderr.strip().removeprefix("hyperstat: error: ").replace(str(bad), bad.name)
    assert shown == want and "\n" not in shown
    good = ROOT / "fixtures" / "ring5.json"
    page.set_input_files("#upload", str(good))
    want = run_json(cli, "analyze", str(good))
    page.wait_for_function(f"document.getElementById('k').textContent == '{want['euler']['k']}'")
    assert euler_on_page(page) == {k: want["euler"][k] for k in ("k", "g", "lambda", "epsilon")}
    assert text(page, "#upload-error") == ""
    # The file given on the command line is offered too.
    assert "ring4.json" in page.inner_text("#scene")


def test_every_face_of_a_periodic_packing_is_drawn_across_the_cells_edge(served_page, cli):
    page = served_page.page
    page.click("#tab-packing")
    torus = ROOT / "fixtures" / "periodic" / "torus-500.json"
    want = run_json(cli, "analyze", str(torus))
    page.set_input_files("#upload", str(torus))
    page.wait_for_function(f"document.getElementById('k').textContent == '{want['euler']['k']}'")
    drawn = page.evaluate("""() => {
        const ps = [...document.querySelectorAll('#packing-svg polygon')];
        const loops = new Set(ps.map((p) => p.getAttribute('data-loop')));
        const clipped = ps.filter((p) => p.getAttribute('clip-path')).length;
        return { loops: loops.size, clipped };
    }""")
    # One face a loop of the report, each drawn (a face crossing the cell's edge also at its
    # images one period over, clipped to the cell).
    assert drawn["loops"] == want["euler"]["lambda"]
    assert drawn["clipped"] > 0
    shot(page, "served", "periodic")


def raw_get(url, path):
    u = urllib.parse.urlparse(url)
    with socket.create_connection((u.hostname, u.port), timeout=60) as s:
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), body


def test_no_file_outside_the_given_ones_is_served(server):
    for path in ["/../Cargo.toml", "/../../etc/passwd", "/etc/passwd", "/api/../Cargo.toml",
                 "/%2e%2e/Cargo.toml", "/fixtures/ring4.json", "/lesson.js/../../Cargo.toml"]:
        status, body = raw_get(server, path)
        assert status == 404, path
        assert b"[package]" not in body and b"root:" not in body
    status, body = raw_get(server, "/lesson.js")
    assert status == 200 and b"LESSON_DATA" in body


def test_a_huge_upload_is_refused_with_a_one_line_error(server):
    u = urllib.parse.urlparse(server)
    # Refused from its Content-Length, at once: a server that waited for the body would time out.
    with socket.create_connection((u.hostname, u.port), timeout=20) as s:
        s.sendall(b"POST /api/upload?name=big.json HTTP/1.1\r\nHost: x\r\nContent-Length: 999999999\r\nConnection: close\r\n\r\n{")
        data = s.recv(65536)
    head, _, body = data.partition(b"\r\n\r\n")
    assert int(head.split()[1]) == 413
    err = json.loads(body)["error"]
    assert err.startswith("big.json: 999999999 bytes is larger than the 8 MiB") and "\n" not in err
