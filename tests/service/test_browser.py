"""Browser test of the service's page: headless Debian Chromium (chromedriver, selenium) logs in
with the token, uploads a mesh, places it, sees it drawn on the platform, submits, watches the
job finish on the job page with its accuracy picture, moves the layer slider, and downloads the STL (checked against
the server's SHA-256 and the bytes of the API). Skips when Chromium or selenium is missing."""
import glob
import os
import shutil
import tempfile
import time
import unittest

from service_harness import TOKEN, Server, sha256, small_cube_stl

try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service as ChromeService
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as EC
    from selenium.webdriver.support.ui import Select, WebDriverWait
    HAVE_SELENIUM = True
except ImportError:
    HAVE_SELENIUM = False

CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


@unittest.skipUnless(HAVE_SELENIUM and os.path.exists(CHROMIUM) and os.path.exists(DRIVER),
                     "needs Debian's chromium, chromium-driver and python3-selenium")
class BrowserTest(unittest.TestCase):
    def setUp(self):
        self.server = Server().start()
        self.tmp = tempfile.mkdtemp(prefix="nuoffset_browser_")
        self.downloads = os.path.join(self.tmp, "downloads")
        os.makedirs(self.downloads)
        self.mesh = os.path.join(self.tmp, "bracket.stl")
        with open(self.mesh, "wb") as f:
            f.write(small_cube_stl(0.5))
        o = webdriver.ChromeOptions()
        o.binary_location = CHROMIUM
        for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                     "--no-first-run", "--disable-background-networking",
                     "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
                     "--user-data-dir=" + os.path.join(self.tmp, "profile")):
            o.add_argument(flag)
        o.add_experimental_option("prefs", {"download.default_directory": self.downloads,
                                            "download.prompt_for_download": False})
        self.driver = webdriver.Chrome(service=ChromeService(DRIVER), options=o)
        self.driver.execute_cdp_cmd("Page.setDownloadBehavior",
                                    {"behavior": "allow", "downloadPath": self.downloads})

    def tearDown(self):
        self.driver.quit()
        self.server.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_submit_watch_and_download_through_the_page(self):
        d, wait = self.driver, WebDriverWait(self.driver, 120)
        d.get(f"http://127.0.0.1:{self.server.port}/")
        # A wrong token is refused, the right one lets the page in.
        wait.until(EC.visibility_of_element_located((By.ID, "token"))).send_keys("wrong-token-0123456789")
        d.find_element(By.ID, "login-button").click()
        wait.until(EC.text_to_be_present_in_element((By.ID, "login-error"), "not accepted"))
        d.find_element(By.ID, "token").clear()
        d.find_element(By.ID, "token").send_keys(TOKEN)
        d.find_element(By.ID, "login-button").click()
        wait.until(EC.visibility_of_element_located((By.ID, "submit-form")))
        wait.until(lambda d: len(Select(d.find_element(By.ID, "machine")).options) > 0)
        self.assertIn("viper-pro-like", Select(d.find_element(By.ID, "machine")).first_selected_option.text)
        d.find_element(By.ID, "meshes").send_keys(self.mesh)
        row = wait.until(EC.presence_of_element_located((By.CSS_SELECTOR, "#parts tbody tr")))
        self.assertEqual(row.find_element(By.CSS_SELECTOR, ".p-name").get_attribute("value"), "bracket")
        for cls, value in ((".p-x", "5"), (".p-y", "-4")):
            e = row.find_element(By.CSS_SELECTOR, cls)
            e.clear()
            e.send_keys(value)
        d.find_element(By.ID, "voxel").send_keys("0.01")
        thickness = d.find_element(By.ID, "thickness")
        thickness.clear()
        thickness.send_keys("0.05")
        # The part is drawn inside the platform outline: its footprint's pixels are blue.
        blue = d.execute_script("""
            const c = document.getElementById('platform'), g = c.getContext('2d');
            const s = Math.min((c.width - 20) / 30, (c.height - 20) / 25);
            const px = g.getImageData(Math.round(c.width / 2 + 5 * s), Math.round(c.height / 2 + 4 * s), 1, 1).data;
            return [px[0], px[1], px[2]];""")
        self.assertGreater(blue[2], blue[0], f"no part drawn at (5, -4): {blue}")
        self.assertNotIn("Off the platform", d.find_element(By.ID, "platform-note").text)
        d.find_element(By.ID, "want-evaluate").click()
        d.find_element(By.ID, "submit-button").click()
        wait.until(EC.text_to_be_present_in_element((By.ID, "submit-status"), "Submitted job"))
        jid = d.find_element(By.ID, "job-id").text
        self.assertRegex(jid, r"^[0-9a-f]{32}$")
        # The queue lists it; the job page shows it done with its figures and layers.
        wait.until(EC.presence_of_element_located((By.CSS_SELECTOR, f'#jobs tr[data-id="{jid}"]')))
        wait.until(EC.text_to_be_present_in_element((By.ID, "job-state"), "done"))
        wait.until(EC.presence_of_element_located((By.CSS_SELECTOR, "#job-figures table tbody tr")))
        cells = [c.text for c in d.find_elements(By.CSS_SELECTOR, "#job-figures tbody tr td")]
        self.assertEqual(cells[0], "bracket")
        self.assertGreater(int(cells[2]), 0)  # triangles
        wait.until(EC.visibility_of_element_located((By.ID, "accuracy")))
        wait.until(lambda d: d.execute_script(
            "const i = document.getElementById('accuracy-image'); return i.complete && i.naturalWidth > 500;"))
        wait.until(EC.visibility_of_element_located((By.ID, "layer-viewer")))
        slider = d.find_element(By.ID, "layer-slider")
        self.assertGreater(int(slider.get_attribute("max")), 3)
        d.execute_script("arguments[0].value = 3; arguments[0].dispatchEvent(new Event('input'));", slider)
        wait.until(EC.text_to_be_present_in_element((By.ID, "layer-label"), "layer 4 of"))
        wait.until(lambda d: d.execute_script(
            "const i = document.querySelector('#layer-image img'); return i && i.complete && i.naturalWidth > 0;"))
        # Download the STL through the page.
        d.find_element(By.CSS_SELECTOR, 'a.download[data-name="bracket.stl"]').click()
        wait.until(EC.text_to_be_present_in_element((By.ID, "download-status"), "SHA-256 matches"))
        deadline = time.time() + 60
        got = []
        while time.time() < deadline:
            got = [p for p in glob.glob(os.path.join(self.downloads, "bracket*.stl"))]
            if got and not glob.glob(os.path.join(self.downloads, "*.crdownload")):
                break
            time.sleep(0.2)
        self.assertTrue(got, os.listdir(self.downloads))
        with open(got[0], "rb") as f:
            downloaded = f.read()
        api = self.server.get(f"/v1/jobs/{jid}/files/bracket.stl").body
        self.assertEqual(sha256(downloaded), sha256(api))
        self.assertGreater(len(downloaded), 84)


if __name__ == "__main__":
    unittest.main(verbosity=2)
