"""A person takes the whole survey in a real browser (Debian's Chromium driven by Playwright).

The path: welcome (with Prolific ids in the URL) → consent → demographics → resume code →
instructions → videos, rated once each has played → "save and continue later" → on another
device (a new browser profile, phone-sized) the resume code, mistyped first → a reload in the
middle of a video → the rest → completion code; then the admin view. On the way the answers to
the creation, a rating, the save, the resume and the completion are lost (the server applied
the request, the connection broke before its answer arrived): the page sends each again and
goes on as if nothing had happened. Screenshots of every step go to
out/screenshots/survey/<backend>/ (look at them).
"""

from __future__ import annotations

import re
import shutil
import tempfile
from pathlib import Path

import httpx
import pytest
from survey_helpers import ADMIN, ADMIN_TOKEN, REPO, ServerProcess

ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SHOTS = REPO / "out" / "screenshots" / "survey"


@pytest.fixture
def browser(chromium_executable):
    from playwright.sync_api import sync_playwright

    profiles: list[str] = []
    with sync_playwright() as pw:
        contexts = []

        def open_device(**options):
            """A new browser profile (a fresh --user-data-dir): another device."""
            profile = tempfile.mkdtemp(prefix="respira-chromium-")
            profiles.append(profile)
            context = pw.chromium.launch_persistent_context(
                profile, executable_path=str(chromium_executable), headless=True, args=ARGS, **options
            )
            contexts.append(context)
            return context

        yield open_device
        for context in contexts:
            context.close()
    for profile in profiles:
        shutil.rmtree(profile, ignore_errors=True)


class Steps:
    def __init__(self, folder: Path):
        self.folder = folder
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        self.n = 0

    def shot(self, page, name: str, full: bool = False) -> None:
        self.n += 1
        page.screenshot(path=str(self.folder / f"{self.n:02d}-{name}.png"), full_page=full)


def watch_page(page, errors: list[str]):
    page.on("pageerror", lambda error: errors.append(str(error)))
    return page


def progress_is(page, position: int) -> None:
    from playwright.sync_api import expect

    expect(page.locator("#progress-text")).to_have_text(f"Video {position} of 28", timeout=20_000)


def rate_one(page, position: int) -> tuple[str, int]:
    """Wait for the video of trial ``position`` to end, check the buttons were closed until then,
    click the rating ``rating_for(position)``; (the state shown, the rating clicked)."""
    value = rating_for(position)
    page.wait_for_selector("video.stimulus")
    shown = int(re.search(r"Video (\d+) of 28", page.locator("#progress-text").inner_text()).group(1))
    assert shown == position
    state = page.evaluate("""() => {
        const v = document.querySelector('video.stimulus');
        const buttons = [...document.querySelectorAll('button.rating')];
        return {ended: v.ended, closed: buttons.every(b => b.disabled), n: buttons.length};
    }""")
    assert state["n"] == 10
    assert state["ended"] or state["closed"], "a rating button was open before the video ended"
    page.wait_for_selector("button.rating:not([disabled])", timeout=20_000)
    kicker = page.locator(".trial-kicker").inner_text()
    page.get_by_role("button", name=f"rating {value}", exact=True).click()
    return kicker.split("·")[0].strip().lower(), value


def rating_for(position: int) -> int:
    return (position * 7) % 10 + 1


class LoseAnswers:
    """Route handler: the first request to each of ``paths`` reaches the server (which applies
    it) and its answer is lost on the way back (the connection is reset)."""

    def __init__(self, *paths: str):
        self.waiting = set(paths)
        self.lost: list[str] = []

    def __call__(self, route) -> None:
        path = "/" + route.request.url.split("/", 3)[3]
        if route.request.method == "POST" and path in self.waiting:
            self.waiting.discard(path)
            route.fetch()  # the server gets the request and answers; the page never sees it
            self.lost.append(path)
            route.abort("connectionreset")
        else:
            route.continue_()


def test_a_person_takes_the_whole_survey(backend, db_url, stimuli, dist, browser):
    steps = Steps(SHOTS / backend)
    errors: list[str] = []
    clicked: dict[int, tuple[str, int]] = {}
    with ServerProcess(db_url, stimuli) as server:
        laptop = browser(viewport={"width": 1100, "height": 980})
        lose_laptop = LoseAnswers("/api/participants", "/api/session/ratings", "/api/session/save")
        laptop.route("**/api/**", lose_laptop)
        page = watch_page(laptop.new_page(), errors)
        page.goto(f"{server.url}/?PROLIFIC_PID=5f1a2b3c4d5e6f7a8b9c0d1e&STUDY_ID=S1&SESSION_ID=X1")
        page.get_by_role("button", name="Start", exact=True).wait_for()
        assert "PROLIFIC_PID" not in page.url  # the ids leave the address bar at once
        # a Prolific id is stored: pseudonymous, and for how long
        welcome = page.locator(".card").inner_text()
        assert "Pseudonymous" in welcome and "Prolific ID" in welcome and "30 days" in welcome, welcome
        assert "Anonymous" not in welcome
        assert "Pseudonymous study" in page.locator("#foot").inner_text()
        steps.shot(page, "welcome")
        page.get_by_role("button", name="Start", exact=True).click()

        page.get_by_role("button", name="I agree — continue").wait_for()
        consent = page.locator(".card").inner_text()
        assert "Your answers are pseudonymous" in consent and "30 days" in consent, consent
        assert "voluntary and anonymous" not in consent
        steps.shot(page, "consent")
        page.get_by_role("button", name="I agree — continue").click()

        page.get_by_text("About you").wait_for()
        page.locator("#jspsych-survey-multi-choice-next").click()  # nothing chosen: the form stays
        assert page.get_by_text("About you").is_visible()
        steps.shot(page, "demographics")
        for label in ("21–30 years", "female", "Masters", "Europe"):
            page.get_by_label(label, exact=True).check()
        steps.shot(page, "demographics-filled")
        page.locator("#jspsych-survey-multi-choice-next").click()

        code_box = page.locator("[data-testid=resume-code]")
        code_box.wait_for()
        code = code_box.inner_text().strip()
        assert re.fullmatch(r"[0-9A-Z]{5}(-[0-9A-Z]{5}){3}", code)
        steps.shot(page, "resume-code")
        page.get_by_role("button", name="Continue", exact=True).click()

        for i, title in enumerate(("What you will see", "How to rate", "Breaks")):
            page.get_by_text(title).wait_for()
            steps.shot(page, f"instructions-{i + 1}")
            page.locator("#jspsych-instructions-next").click()

        # the first video: playing, then ended with the scale open
        page.wait_for_selector("video.stimulus")
        progress_is(page, 1)
        steps.shot(page, "video-playing")
        page.wait_for_selector("button.rating:not([disabled])", timeout=20_000)
        steps.shot(page, "video-ended")
        for position in range(1, 6):
            progress_is(page, position)
            clicked[position] = rate_one(page, position)
        progress_is(page, 6)

        # save and continue later
        page.wait_for_selector("video.stimulus")
        page.get_by_role("button", name="Save and continue later").click()
        page.get_by_text("Your progress is saved").wait_for()
        assert page.locator("[data-testid=resume-code]").inner_text().strip() == code
        steps.shot(page, "saved")
        laptop.close()

        # another device: a phone-sized screen, the code typed by hand (first with a typo)
        phone = browser(viewport={"width": 390, "height": 780}, is_mobile=True, has_touch=True)
        lose_phone = LoseAnswers("/api/session/resume", "/api/session/complete")
        phone.route("**/api/**", lose_phone)
        page = watch_page(phone.new_page(), errors)
        page.goto(server.url + "/")
        page.get_by_role("button", name="I have a resume code").click()
        wrong = code[:-1] + ("A" if code[-1] != "A" else "B")
        page.locator("#code").fill(wrong.lower())
        page.locator("#jspsych-survey-html-form-next").click()
        page.get_by_role("alert").wait_for()
        assert "does not belong to this survey" in page.get_by_role("alert").inner_text()
        steps.shot(page, "resume-typo")
        page.locator("#code").fill(code.lower().replace("-", " "))
        page.locator("#jspsych-survey-html-form-next").click()
        page.get_by_text("You have rated").wait_for()
        assert "5 of 28" in page.locator(".card").inner_text()
        steps.shot(page, "welcome-back")
        page.get_by_role("button", name="Continue", exact=True).click()

        progress_is(page, 6)
        page.wait_for_selector("video.stimulus")
        steps.shot(page, "phone-video")
        for position in range(6, 9):
            progress_is(page, position)
            clicked[position] = rate_one(page, position)

        # a reload in the middle of a video: the same video again
        progress_is(page, 9)
        page.wait_for_selector("video.stimulus")
        before = page.locator(".trial-kicker").inner_text()
        page.reload()
        page.get_by_text("Welcome back").wait_for()
        page.get_by_role("button", name="Continue", exact=True).click()
        progress_is(page, 9)
        page.wait_for_selector("video.stimulus")
        assert page.locator(".trial-kicker").inner_text() == before
        for position in range(9, 29):
            progress_is(page, position)
            clicked[position] = rate_one(page, position)

        page.locator("[data-testid=completion-code]").wait_for()
        completion = page.locator("[data-testid=completion-code]").inner_text().strip()
        assert re.fullmatch(r"[0-9A-Z]{5}-[0-9A-Z]{5}", completion)
        steps.shot(page, "completed")
        page.reload()  # still the end page, with the same code
        page.locator("[data-testid=completion-code]").wait_for()
        assert page.locator("[data-testid=completion-code]").inner_text().strip() == completion

        # the admin view
        admin = watch_page(browser(viewport={"width": 1100, "height": 900}).new_page(), errors)
        admin.goto(server.url + "/admin")
        admin.locator("#token").fill("not the token at all")
        admin.locator("#enter").click()
        admin.get_by_role("alert").wait_for()
        assert "wrong" in admin.get_by_role("alert").inner_text()
        steps.shot(admin, "admin-wrong-token")
        admin.locator("#token").fill(ADMIN_TOKEN)
        admin.locator("#enter").click()
        admin.get_by_text("Ratings per state").wait_for()
        steps.shot(admin, "admin-progress", full=True)
        with admin.expect_download() as download:
            admin.get_by_role("button", name="ratings.csv").click()
        csv_lines = Path(download.value.path()).read_text().splitlines()
        assert csv_lines[0] == (
            "participant,state,condition,position,rating,response_time_ms,rated_at,play_to_rating_ms,presets"
        )
        assert len(csv_lines) == 29

        rows = httpx.get(server.url + "/api/admin/ratings.json", headers=ADMIN).json()
        people = httpx.get(server.url + "/api/admin/participants.json", headers=ADMIN).json()
        # paid: the admin erases the platform ids of the completed sessions
        assert admin.locator("[data-testid=repeated] b").inner_text() == "0"
        admin.once("dialog", lambda dialog: dialog.accept())
        admin.get_by_role("button", name="Erase the platform ids of completed sessions").click()
        admin.get_by_text("Erased the platform ids of 1 completed session(s).").wait_for()
        steps.shot(admin, "admin-erased", full=True)
        erased = httpx.get(server.url + "/api/admin/participants.json", headers=ADMIN).json()
    assert errors == []
    assert sorted(lose_laptop.lost + lose_phone.lost) == sorted(
        ["/api/participants", "/api/session/ratings", "/api/session/save"]
        + ["/api/session/resume", "/api/session/complete"]
    )
    # what the person clicked is what is stored, in the order the person saw the states
    assert len(rows) == 28 and len({r["participant"] for r in rows}) == 1
    for row in rows:
        assert clicked[row["position"]] == (row["state"], row["rating"])
        assert row["rating"] == rating_for(row["position"])
        assert 0 <= row["response_time_ms"] < 60_000
        # the server's own time covers the video (0.5 s, less the 250 ms slack) and the click
        assert row["play_to_rating_ms"] >= 250 + row["response_time_ms"] - 100
    assert [clicked[p][0] for p in range(1, 29, 2)] == [clicked[p][0] for p in range(2, 29, 2)]
    (person,) = people
    assert person["completion_code"] == completion and person["ratings"] == 28
    assert (person["age"], person["gender"], person["education"], person["region"]) == (
        "21-30",
        "female",
        "masters",
        "europe",
    )
    assert (
        person["platform"],
        person["platform_pid"],
        person["platform_study"],
        person["platform_session"],
    ) == ("prolific", "5f1a2b3c4d5e6f7a8b9c0d1e", "S1", "X1")
    assert person["saves"] == 1 and person["resumes"] >= 2
    assert person["platform_sessions"] == 1
    assert [
        (e["platform"], e["platform_pid"], e["platform_study"], e["platform_session"]) for e in erased
    ] == [("prolific", None, None, None)]


def test_declining_consent_stores_nothing(backend, db_url, stimuli, dist, browser):
    errors: list[str] = []
    with ServerProcess(db_url, stimuli) as server:
        page = watch_page(browser(viewport={"width": 1100, "height": 820}).new_page(), errors)
        page.goto(server.url + "/")
        page.get_by_role("button", name="Start", exact=True).wait_for()
        welcome = page.locator(".card").inner_text()
        assert "Anonymous" in welcome and "seudonymous" not in welcome, welcome  # no platform id
        assert "Anonymous study" in page.locator("#foot").inner_text()
        page.get_by_role("button", name="Start", exact=True).click()
        page.get_by_role("button", name="I do not agree").wait_for()
        consent = page.locator(".card").inner_text()
        assert "voluntary and anonymous" in consent and "seudonymous" not in consent, consent
        page.get_by_role("button", name="I do not agree").click()
        page.get_by_text("Nothing has been stored").wait_for()
        if backend == "sqlite":
            Steps(SHOTS / "declined").shot(page, "declined")
        progress = httpx.get(server.url + "/api/admin/progress", headers=ADMIN).json()
    assert progress["participants"]["started"] == 0 and errors == []


def test_a_within_subjects_survey_of_two_sets_in_the_browser(tmp_path, stimuli, stimuli_b, dist, browser):
    """Two preset sets, within subjects: the pages speak of 56 videos, four for each state in
    two pairs; a state's video is "k of 4"; the admin view has a table per set."""
    steps = Steps(SHOTS / "within")
    errors: list[str] = []
    extra = ("--stimuli", str(stimuli_b), "--design", "within")
    with ServerProcess(f"sqlite:///{tmp_path / 'within.db'}", stimuli, extra=extra) as server:
        page = watch_page(browser(viewport={"width": 1100, "height": 980}).new_page(), errors)
        page.goto(server.url + "/")
        page.get_by_role("button", name="Start", exact=True).wait_for()
        welcome = page.locator(".card").inner_text()
        assert "56 short videos, four for each of 14 states" in welcome, welcome
        steps.shot(page, "welcome")
        page.get_by_role("button", name="Start", exact=True).click()
        page.get_by_role("button", name="I agree — continue").click()
        page.get_by_text("About you").wait_for()
        for label in ("31–40 years", "male", "college", "Asia"):
            page.get_by_label(label, exact=True).check()
        page.locator("#jspsych-survey-multi-choice-next").click()
        page.locator("[data-testid=resume-code]").wait_for()
        page.get_by_role("button", name="Continue", exact=True).click()
        page.get_by_text("What you will see").wait_for()
        seen = page.locator(".card").inner_text()
        assert "56 short videos of a virtual human, four for each of these 14" in seen, seen
        assert "Each state comes in two pairs" in seen, seen
        steps.shot(page, "instructions")
        for _ in range(3):
            page.locator("#jspsych-instructions-next").click()
        from playwright.sync_api import expect

        for position in (1, 2, 3):
            page.wait_for_selector("video.stimulus")
            expect(page.locator("#progress-text")).to_have_text(f"Video {position} of 56", timeout=20_000)
            kicker = page.locator(".trial-kicker").inner_text()
            assert re.search(r"video [1-4] of 4$", kicker, re.IGNORECASE), kicker
            if position == 1:
                steps.shot(page, "first-video")
            page.wait_for_selector("button.rating:not([disabled])", timeout=20_000)
            page.get_by_role("button", name="rating 5", exact=True).click()
        expect(page.locator("#progress-text")).to_have_text("Video 4 of 56", timeout=20_000)
        rows = httpx.get(server.url + "/api/admin/ratings.json", headers=ADMIN).json()
        assert [r["position"] for r in rows] == [1, 2, 3] and all(r["presets"] for r in rows)
        admin = watch_page(browser(viewport={"width": 1100, "height": 900}).new_page(), errors)
        admin.goto(server.url + "/admin")
        admin.locator("#token").fill(ADMIN_TOKEN)
        admin.locator("#enter").click()
        admin.get_by_text("Sessions per design and set").wait_for()
        for name in ("paper2010", "respira2026"):
            heading = admin.locator(f"[data-testid=set-{name}]").inner_text()
            n = sum(r["presets"] == name for r in rows)
            assert heading.startswith(f"{name}: {n} ratings"), heading
        assert "This server runs within subjects" in admin.locator("[data-testid=design]").inner_text()
        steps.shot(admin, "admin", full=True)
    assert errors == []
