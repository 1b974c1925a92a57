"""API tests of `vdb_nuoffset serve`: every route's happy path, 400/401/404/409/413/429,
cancel, Range, and the security rules (tokens, names, sizes, JSON depth, bind)."""
import json
import os
import re
import subprocess
import time
import unittest

from service_harness import (CLI, SOURCE, TOKEN, Server, cube_job, multipart, read_stl_triangles, sha256,
                             small_cube_stl)

ZERO_ID = "0" * 32


class ApiTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server().start()
        r = cls.server.submit(cube_job(layers=True))
        assert r.status == 201, r.body
        cls.job = cls.server.wait(r.json()["id"])
        assert cls.job["state"] == "done", cls.job

    @classmethod
    def tearDownClass(cls):
        cls.server.close()

    def test_public_routes_need_no_token(self):
        r = self.server.get("/healthz", token=None)
        self.assertEqual(r.status, 200)
        self.assertEqual(r.json()["status"], "ok")
        for page, marker in (("/", b"<title>vdb_nuoffset"), ("/app.js", b"/v1/jobs"), ("/style.css", b"body")):
            r = self.server.get(page, token=None)
            self.assertEqual(r.status, 200, page)
            self.assertIn(marker, r.body, page)

    def test_every_api_route_needs_the_token(self):
        jid = self.job["id"]
        routes = [("GET", "/v1/jobs"), ("POST", "/v1/jobs"), ("GET", f"/v1/jobs/{jid}"),
                  ("DELETE", f"/v1/jobs/{jid}"), ("GET", f"/v1/jobs/{jid}/files"),
                  ("GET", f"/v1/jobs/{jid}/files/cube.stl"), ("GET", "/v1/machines"),
                  ("GET", "/metrics"), ("GET", f"/v1/jobs/{ZERO_ID}")]
        for token in (None, "wrong-token-0123456789abcdef", TOKEN + "x", TOKEN[:-1]):
            for method, path in routes:
                r = self.server.request(method, path, token=token)
                self.assertEqual(r.status, 401, f"{method} {path} with {token!r}")
                self.assertIn("token", r.json()["error"])
                self.assertEqual(r.headers.get("WWW-Authenticate"), "Bearer")
        # A non-Bearer scheme is refused too.
        r = self.server.request("GET", "/v1/jobs", token=None, headers={"Authorization": "Basic " + TOKEN})
        self.assertEqual(r.status, 401)
        # The job was not cancelled by the unauthorised DELETE.
        self.assertEqual(self.server.get(f"/v1/jobs/{jid}").json()["state"], "done")

    def test_submitted_job_runs_and_its_files_download(self):
        jid = self.job["id"]
        self.assertRegex(jid, r"^[0-9a-f]{32}$")
        self.assertEqual(self.job["progress"], 1.0)
        self.assertEqual(self.job["parts"], 1)
        self.assertIsNone(self.job["error"])
        listed = self.server.get(f"/v1/jobs/{jid}/files").json()["files"]
        names = [f["name"] for f in listed]
        for n in ("cube.stl", "cube.vdb", "job_report.json", "platform.cli"):
            self.assertIn(n, names)
        self.assertTrue(any(re.match(r"svg/layer_\d+\.svg$", n) for n in names), names)
        for f in listed:
            r = self.server.get(f["url"])
            self.assertEqual(r.status, 200, f["name"])
            self.assertEqual(len(r.body), f["size"], f["name"])
            self.assertEqual(sha256(r.body), f["sha256"], f["name"])
            self.assertEqual(r.headers.get("ETag"), '"' + f["sha256"] + '"')
        stl = self.server.get(f"/v1/jobs/{jid}/files/cube.stl").body
        report = json.loads(self.server.get(f"/v1/jobs/{jid}/files/job_report.json").body)
        self.assertEqual(read_stl_triangles(stl), report["parts"][0]["output"]["triangles"])
        self.assertGreater(read_stl_triangles(stl), 12)
        report = self.server.get(f"/v1/jobs/{jid}/files/job_report.json").json()
        self.assertEqual(report["parts"][0]["name"], "cube")
        self.assertEqual(report["parts"][0]["output"]["file"], "cube.stl")  # no server paths
        self.assertNotIn(self.server.data, json.dumps(report))
        cli = self.server.get(f"/v1/jobs/{jid}/files/platform.cli").body
        self.assertTrue(cli.startswith(b"$$HEADERSTART"), cli[:40])

    def test_result_equals_a_cli_run_of_the_same_job(self):
        work = os.path.join(self.server.tmp, "cli_run")
        os.makedirs(work)
        with open(os.path.join(work, "cube.stl"), "wb") as f:
            f.write(small_cube_stl())
        job = cube_job(layers=True)
        with open(os.path.join(work, "job.json"), "w") as f:
            json.dump(job, f)
        subprocess.run([CLI, "-q", "job", "job.json", "-o", "out"], cwd=work, check=True)
        with open(os.path.join(work, "out", "cube.stl"), "rb") as f:
            self.assertEqual(sha256(f.read()),
                             sha256(self.server.get(f"/v1/jobs/{self.job['id']}/files/cube.stl").body))

    def test_submit_command_uploads_waits_and_downloads(self):
        work = os.path.join(self.server.tmp, "submit_cli")
        os.makedirs(os.path.join(work, "meshes"))
        with open(os.path.join(work, "meshes", "block.stl"), "wb") as f:
            f.write(small_cube_stl(0.3))
        with open(os.path.join(work, "tokens"), "w") as f:
            f.write(TOKEN + "\n")
        # The job names its mesh by a path and its machine by a profile file with a table.
        src = SOURCE
        job = cube_job(name="block", file="meshes/block.stl", voxel=0.01)
        job["machine"] = os.path.join(src, "assets", "machines", "viper-pro-like-table.json")
        with open(os.path.join(work, "platform.json"), "w") as f:
            json.dump(job, f)
        p = subprocess.run([CLI, "-q", "submit", "--server", f"http://127.0.0.1:{self.server.port}",
                            "--token-file", "tokens", "platform.json", "-o", "results"],
                           cwd=work, capture_output=True, text=True, timeout=300)
        self.assertEqual(p.returncode, 0, p.stderr)
        jid, state = p.stdout.split()
        self.assertEqual(state, "done")
        files = self.server.get(f"/v1/jobs/{jid}/files").json()["files"]
        for f in files:
            with open(os.path.join(work, "results", f["name"]), "rb") as fh:
                self.assertEqual(sha256(fh.read()), f["sha256"], f["name"])
        report = json.load(open(os.path.join(work, "results", "job_report.json")))
        self.assertEqual(report["machine"]["model"], "table")
        self.assertFalse([n for n in os.listdir(os.path.join(work, "results")) if ".tmp" in n])
        # A job the server refuses: exit 2 and its message.
        job["parts"][0]["at"] = [100, 100]
        with open(os.path.join(work, "bad.json"), "w") as f:
            json.dump(job, f)
        p = subprocess.run([CLI, "-q", "submit", "--server", f"http://127.0.0.1:{self.server.port}",
                            "--token-file", "tokens", "bad.json", "--wait"],
                           cwd=work, capture_output=True, text=True, timeout=300)
        self.assertEqual(p.returncode, 2)
        self.assertIn("HTTP 400", p.stderr)
        self.assertIn("leaves the platform", p.stderr)
        # No token: refused with the server's message.
        p = subprocess.run([CLI, "-q", "submit", "--server", f"http://127.0.0.1:{self.server.port}",
                            "platform.json"], cwd=work, capture_output=True, text=True, timeout=60)
        self.assertEqual(p.returncode, 2)
        self.assertIn("HTTP 401", p.stderr)

    def test_server_held_machine(self):
        machines = os.path.join(self.server.data, "machines")
        os.makedirs(machines, exist_ok=True)
        src = SOURCE
        with open(os.path.join(src, "assets", "machines", "viper-pro-like-table.json")) as f:
            profile = json.load(f)
        profile["name"] = "shop-viper-3"
        profile["calibration_table"] = os.path.join(src, "assets", "tables", "viper-pro-like_1in.csv")
        with open(os.path.join(machines, "shop-viper-3.json"), "w") as f:
            json.dump(profile, f)
        listed = {m["name"]: m for m in self.server.get("/v1/machines").json()["machines"]}
        self.assertTrue(listed["shop-viper-3"]["held_by_server"])
        self.assertTrue(listed["shop-viper-3"]["calibrated"])
        job = cube_job(voxel=0.01)
        job["machine"] = "shop-viper-3"
        r = self.server.submit(job)
        self.assertEqual(r.status, 201, r.body)
        self.assertEqual(self.server.wait(r.json()["id"])["state"], "done")
        # An uploaded calibration table in an inline machine.
        job["machine"] = {"profile": "viper-pro-like", "calibration_table": "table.csv"}
        table = open(os.path.join(src, "assets", "tables", "viper-pro-like_1in.csv"), "rb").read()
        r = self.server.submit(job, files=[("cube.stl", "cube.stl", small_cube_stl()),
                                           ("table.csv", "table.csv", table)])
        self.assertEqual(r.status, 201, r.body)
        jid = r.json()["id"]
        self.assertEqual(self.server.wait(jid)["state"], "done")
        report = self.server.get(f"/v1/jobs/{jid}/files/job_report.json").json()
        self.assertEqual(report["machine"]["model"], "table")

    def test_accuracy_picture_on_request(self):
        job = cube_job(voxel=0.01)
        job["evaluate"] = True
        r = self.server.submit(job)
        self.assertEqual(r.status, 201, r.body)
        final = self.server.wait(r.json()["id"])
        self.assertEqual(final["state"], "done", final)
        png = self.server.get(f"/v1/jobs/{final['id']}/files/accuracy.png")
        self.assertEqual(png.status, 200)
        self.assertTrue(png.body.startswith(b"\x89PNG\r\n\x1a\n"))
        self.assertEqual(png.headers["Content-Type"], "image/png")
        ev = self.server.get(f"/v1/jobs/{final['id']}/files/evaluation_report.json").json()
        self.assertEqual(len(ev["parts"]), 1)
        for bad, path in ((lambda j: j.update(machine={"profile": "viper-pro-like"}), "machine"),
                          (lambda j: j["parts"][0].update(lift=0.1), "parts[0].lift"),
                          (lambda j: j["parts"][0].update(voxel=0.01), "parts[0].voxel"),
                          (lambda j: j.update(evaluate="yes"), "evaluate")):
            job = cube_job(voxel=0.01)
            job["evaluate"] = True
            bad(job)
            r = self.server.submit(job)
            self.assertEqual(r.status, 400, r.body)
            self.assertEqual(r.json()["path"], path)

    def test_range_requests(self):
        url = f"/v1/jobs/{self.job['id']}/files/cube.stl"
        whole = self.server.get(url).body
        r = self.server.get(url, headers={"Range": "bytes=0-99"})
        self.assertEqual(r.status, 206)
        self.assertEqual(r.body, whole[:100])
        self.assertEqual(r.headers["Content-Range"], f"bytes 0-99/{len(whole)}")
        r = self.server.get(url, headers={"Range": "bytes=1000-"})
        self.assertEqual(r.status, 206)
        self.assertEqual(r.body, whole[1000:])
        r = self.server.get(url, headers={"Range": "bytes=-50"})
        self.assertEqual(r.status, 206)
        self.assertEqual(r.body, whole[-50:])
        r = self.server.get(url, headers={"Range": f"bytes={len(whole) + 10}-"})
        self.assertEqual(r.status, 416)

    def test_list_machines_metrics(self):
        jobs = self.server.get("/v1/jobs").json()["jobs"]
        self.assertIn(self.job["id"], [j["id"] for j in jobs])
        machines = {m["name"]: m for m in self.server.get("/v1/machines").json()["machines"]}
        self.assertEqual(machines["viper-pro-like"]["platform"], [30, 25])
        self.assertEqual(machines["viper-pro-like"]["unit"], "in")
        m = self.server.get("/metrics")
        self.assertEqual(m.status, 200)
        self.assertTrue(m.headers["Content-Type"].startswith("text/plain"))
        text = m.body.decode()
        for metric in ("nuoffset_queue_length", "nuoffset_jobs_running", "nuoffset_result_bytes",
                       'nuoffset_stage_seconds_total{stage="erode"}'):
            self.assertIn(metric, text)
        done = re.search(r'^nuoffset_jobs\{state="done"\} (\d+)$', text, re.M)
        self.assertGreaterEqual(int(done.group(1)), 1)

    def test_not_found(self):
        self.assertEqual(self.server.get(f"/v1/jobs/{ZERO_ID}").status, 404)
        self.assertEqual(self.server.get(f"/v1/jobs/{ZERO_ID}/files").status, 404)
        self.assertEqual(self.server.request("DELETE", f"/v1/jobs/{ZERO_ID}").status, 404)
        self.assertEqual(self.server.get(f"/v1/jobs/{self.job['id']}/files/nope.stl").status, 404)
        self.assertEqual(self.server.get(f"/v1/jobs/{self.job['id']}/files/..%2Fstore.sqlite").status, 404)
        self.assertEqual(self.server.get("/v1/jobs/not-an-id").status, 404)
        r = self.server.get("/v1/nothing")
        self.assertEqual(r.status, 404)
        self.assertIn("error", r.json())

    def test_cancel_finished_job_is_a_conflict(self):
        r = self.server.request("DELETE", f"/v1/jobs/{self.job['id']}")
        self.assertEqual(r.status, 409)
        self.assertIn("done", r.json()["error"])

    def assertRefused(self, r, status, fragment, path=None):
        self.assertEqual(r.status, status, r.body)
        body = r.json()
        self.assertIn(fragment, body["error"])
        if path is not None:
            self.assertEqual(body["path"], path)

    def test_bad_jobs_get_400_with_the_cli_message_and_path(self):
        s = self.server
        before = len(s.get("/v1/jobs?limit=1000").json()["jobs"])
        job = cube_job()
        job["parts"][0]["at"] = [100, 100]
        self.assertRefused(s.submit(job), 400, "leaves the platform", "parts[0]")
        job = cube_job()
        job["parts"][0]["at"] = "x"
        self.assertRefused(s.submit(job), 400, "must be [x, y]", "parts[0].at")
        job = cube_job()
        job["voxel"] = -1
        self.assertRefused(s.submit(job), 400, "voxel", "voxel")
        self.assertRefused(s.submit(None, job_text="{not json"), 400, "not valid JSON")
        self.assertRefused(s.submit(None, job_text="[1, 2]"), 400, "must be an object")
        job = cube_job()
        job["machine"] = "no-such-machine"
        self.assertRefused(s.submit(job), 400, "unknown machine 'no-such-machine'", "machine")
        job["machine"] = "/etc/passwd"
        self.assertRefused(s.submit(job), 400, "unknown machine", "machine")
        self.assertRefused(s.submit(cube_job(file="other.stl")), 400, "was not uploaded", "parts[0].file")
        # A mesh that is not one.
        self.assertRefused(s.submit(cube_job(), files=[("cube.stl", "cube.stl", b"solid x\nnonsense\n")]),
                           400, "cube.stl")
        body, ctype = multipart({}, [("cube.stl", "cube.stl", small_cube_stl())])
        self.assertRefused(s.request("POST", "/v1/jobs", body, {"Content-Type": ctype}), 400, "'job'")
        self.assertRefused(s.request("POST", "/v1/jobs", b"{}", {"Content-Type": "application/json"}),
                           400, "multipart")
        after = len(s.get("/v1/jobs?limit=1000").json()["jobs"])
        self.assertEqual(before, after, "a refused job was stored")
        self.assertEqual(os.listdir(os.path.join(s.data, "incoming")), [])

    def test_names_with_paths_or_nul_are_refused(self):
        s = self.server
        for bad in ("../cube.stl", "/etc/passwd", "a/b.stl", "..", ".hidden.stl", "c:\\x.stl"):
            self.assertRefused(s.submit(cube_job(file=bad)), 400, "not an upload name",
                               "parts[0].file")
        for bad in ("../cube.stl", "/tmp/cube.stl", "a\\b.stl", ".cube.stl", "cu\0be.stl"):
            self.assertRefused(s.submit(cube_job(file="cube.stl"), files=[("cube.stl", bad, small_cube_stl())]),
                               400, "upload")
        job = cube_job()
        job["layers"] = {"file": "../../escape.cli", "thickness": 0.02}
        self.assertRefused(s.submit(job), 400, "not a plain file name", "layers.file")
        job = cube_job()
        job["machine"] = {"profile": "viper-pro-like", "calibration_table": "/etc/passwd"}
        self.assertRefused(s.submit(job), 400, "not an upload name", "machine.calibration_table")
        job = cube_job()
        job["parts"][0]["name"] = "../evil"
        self.assertRefused(s.submit(job), 400, "name")

    def test_oversized_and_deep_json_are_refused(self):
        deep = "[" * 200 + "]" * 200
        self.assertRefused(self.server.submit(None, job_text='{"a": ' + deep + "}"), 400, "deeper")
        job = cube_job()
        job["padding"] = "x" * (2 << 20)
        self.assertRefused(self.server.submit(job), 413, "limit")


class LimitsTest(unittest.TestCase):
    def test_upload_over_the_limit_is_413(self):
        with Server(extra=["--max-upload", "1"]) as s:
            big = small_cube_stl() + b"\0" * (2 << 20)
            r = s.submit(cube_job(), files=[("cube.stl", "cube.stl", big)])
            self.assertEqual(r.status, 413)
            self.assertIn("upload limit", r.json()["error"])

    def test_finished_jobs_are_deleted_after_keep_days(self):
        with Server(extra=["--keep-days", "0.00002"]) as s:  # 1.7 s
            r = s.submit(cube_job(voxel=0.01))
            jid = r.json()["id"]
            self.assertEqual(s.wait(jid)["state"], "done")
            job_dir = os.path.join(s.data, "jobs", jid)
            self.assertTrue(os.path.isdir(os.path.join(job_dir, "results")))
            # The server forgets the row first and then removes the folder (a crash between the
            # two leaves only a folder, which the next start removes), so a 404 can be seen
            # while the folder is still going: wait for both.
            deadline = time.time() + 30
            while time.time() < deadline and (
                s.get("/v1/jobs/" + jid).status == 200 or os.path.exists(job_dir)
            ):
                time.sleep(0.2)
            self.assertEqual(s.get("/v1/jobs/" + jid).status, 404)
            self.assertFalse(os.path.exists(job_dir))
            # A queued or running job is never deleted: a new one runs to the end.
            r = s.submit(cube_job(voxel=0.004))
            self.assertEqual(s.wait(r.json()["id"])["state"], "done")

    def test_uploads_stream_to_disk(self):
        with Server() as s:
            def peak():
                with open(f"/proc/{s.proc.pid}/status") as f:
                    return next(int(l.split()[1]) << 10 for l in f if l.startswith("VmHWM:"))
            before = peak()
            big = b"\0" * (128 << 20)
            r = s.submit(cube_job(), files=[("cube.stl", "cube.stl", big)])
            self.assertEqual(r.status, 400, r.body[:200])  # not a mesh: refused by the dry run
            self.assertIn("cube.stl", r.json()["error"])
            grown = peak() - before
            self.assertLess(grown, 32 << 20, f"the server held the upload: +{grown >> 20} MiB")
            self.assertEqual(os.listdir(os.path.join(s.data, "incoming")), [])

    def test_too_many_parts_and_triangles(self):
        with Server(extra=["--max-parts", "1", "--max-triangles", "11"]) as s:
            job = cube_job()
            job["parts"].append({"file": "cube.stl", "at": [-3, -2], "name": "second"})
            r = s.submit(job)
            self.assertEqual(r.status, 400)
            self.assertIn("more than the server's limit of 1", r.json()["error"])
            r = s.submit(cube_job())
            self.assertEqual(r.status, 400)
            self.assertIn("12 triangles, more than the server's limit of 11", r.json()["error"])

    def test_full_queue_is_429_and_cancel_works(self):
        with Server(extra=["--max-queue", "1", "--max-running", "1"]) as s:
            slow = cube_job(voxel=0.002)
            slow["parts"][0]["file"] = "big.stl"
            big = open(os.path.join(SOURCE, "assets/demo/cube_1in.stl"), "rb").read()
            running = s.submit(slow, files=[("big.stl", "big.stl", big)]).json()["id"]
            s.wait(running, states=("running",))
            queued = s.submit(cube_job())
            self.assertEqual(queued.status, 201)
            full = s.submit(cube_job())
            self.assertEqual(full.status, 429)
            self.assertIn("queue is full", full.json()["error"])
            self.assertGreater(int(full.headers["Retry-After"]), 0)
            # Cancel the queued job, then the running one.
            qid = queued.json()["id"]
            r = s.request("DELETE", f"/v1/jobs/{qid}")
            self.assertEqual(r.status, 202)
            self.assertEqual(s.get(f"/v1/jobs/{qid}").json()["state"], "cancelled")
            r = s.request("DELETE", f"/v1/jobs/{running}")
            self.assertEqual(r.status, 202)
            final = s.wait(running)
            self.assertEqual(final["state"], "cancelled")
            self.assertEqual(s.get(f"/v1/jobs/{running}/files").json()["files"], [])
            job_dir = os.path.join(s.data, "jobs", running)
            self.assertFalse(os.path.exists(os.path.join(job_dir, "work")), "partial outputs left")
            self.assertFalse(os.path.exists(os.path.join(job_dir, "results")))
            self.assertEqual(s.submit(cube_job()).status, 201)  # room again

    def test_non_loopback_bind_without_token_is_refused(self):
        s = Server(token=False)
        try:
            p = subprocess.run([CLI, "serve", "--data", s.data, "--bind", "0.0.0.0", "--port", "0"],
                               capture_output=True, text=True, timeout=30)
            self.assertEqual(p.returncode, 2)
            self.assertIn("--bind 0.0.0.0", p.stderr)
            self.assertIn("--token-file", p.stderr)
            self.assertFalse(os.path.exists(os.path.join(s.data, "store.sqlite")))
        finally:
            s.close()

    def test_loopback_without_token_file_is_open(self):
        with Server(token=False) as s:
            self.assertEqual(s.get("/v1/jobs", token=None).status, 200)


def _enter(self):
    if self.proc is None:
        self.start()
    return self


Server.__enter__ = _enter
Server.__exit__ = lambda self, *a: self.close()

if __name__ == "__main__":
    unittest.main(verbosity=2)
