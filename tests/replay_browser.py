"""A replay page (diagrams/replay.py) opened in Debian's headless Chromium through Playwright.

No browser download: Playwright drives the `chromium` binary on the PATH (`apt-get install
chromium`; `.ci/run` installs it). Every request that is not for the file itself, inline data or a
blob is refused and recorded, so a page that needs the network shows it.
"""

from __future__ import annotations

import shutil
from pathlib import Path

# The one console message a software-rendered WebGL page may give (Chromium's GL driver, on
# reading pixels back for a screenshot): a performance note, not an error.
ALLOWED_CONSOLE = ("GPU stall due to ReadPixels",)
VIEWPORT = {"width": 1280, "height": 720}


def chromium_path() -> str:
    path = shutil.which("chromium")
    if path is None:
        raise RuntimeError("Debian's `chromium` is not installed (apt-get install -y "
                           "--no-install-recommends chromium; .ci/run installs it)")
    return path


class ReplayPage:
    """One replay page in a headless browser; `close()` ends the browser."""

    def __init__(self, html: Path, timeout_ms: float = 60_000):
        from playwright.sync_api import sync_playwright

        self._playwright = sync_playwright().start()
        self._browser = self._playwright.chromium.launch(
            executable_path=chromium_path(), args=["--no-sandbox", "--disable-gpu"])
        self.page = self._browser.new_page(viewport=VIEWPORT)
        self.page_errors: list[str] = []
        self.console: list[tuple[str, str]] = []
        self.refused: list[str] = []
        url = Path(html).resolve().as_uri()
        self.page.on("pageerror", lambda error: self.page_errors.append(str(error)))
        self.page.on("console", lambda message: self.console.append((message.type,
                                                                     message.text)))

        def route(request_route):
            request = request_route.request
            if request.url == url or request.url.startswith(("data:", "blob:")):
                request_route.continue_()
            else:
                self.refused.append(request.url)
                request_route.abort()
        self.page.route("**/*", route)
        self.page.goto(url)
        self.page.wait_for_function(
            "typeof viewer !== 'undefined' && viewer.animator.duration > 0", timeout=timeout_ms)

    def problems(self) -> list[str]:
        """Page errors, console errors and warnings (but ALLOWED_CONSOLE), refused requests."""
        result = [f"page error: {e}" for e in self.page_errors]
        result += [f"console {kind}: {text}" for kind, text in self.console
                   if kind in ("error", "warning")
                   and not any(allowed in text for allowed in ALLOWED_CONSOLE)]
        return result + [f"network request: {url}" for url in self.refused]

    def evaluate(self, script: str, arg=None):
        return self.page.evaluate(script, arg)

    def show(self, t: float) -> None:
        """Pauses the animation at `t` (s) and lets the page draw it."""
        self.evaluate("(t) => { viewer.animator.pause(); viewer.animator.seek(t); }", t)
        self.page.wait_for_timeout(300)

    def visible(self, name: str) -> bool | None:
        """Whether the scene's object `name` and its parents are visible (None: no such object)."""
        return self.evaluate("""(name) => {
            let o = viewer.scene.getObjectByName(name);
            if (!o) return null;
            for (; o; o = o.parent) if (!o.visible) return false;
            return true; }""", name)

    def screenshot(self, path: Path) -> Path:
        self.page.screenshot(path=str(path))
        return Path(path)

    def close(self) -> None:
        self._browser.close()
        self._playwright.stop()
