"""Fault tests of `vdb_nuoffset serve`: kill -9 during an upload, while jobs are queued, while
one runs and while it writes its results, each followed by a restart; SIGTERM drains; a full
disk fails the job cleanly. After every restart no accepted job is lost, no partial file is
visible, results match their stored checksums and the store passes PRAGMA integrity_check
(read with Python's own sqlite3)."""
import json
import os
import shutil
import socket
import sqlite3
import subprocess
import tempfile
import time
import unittest

from service_harness import (CLI, SOURCE, TOKEN, Server, cube_job, multipart, sha256,
                             small_cube_stl)

BIG = os.path.join(SOURCE, "assets", "demo", "cube_1in.stl")


def slow_job(name="slow", at=(3, 2)):
    job = cube_job(name=name, at=at, voxel=0.004, file="big.stl")
    return job, [("big.stl", "big.stl", open(BIG, "rb").read())]


def job_processes(data):
    """Worker processes of the server on @data still alive."""
    out = subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout
    return [l for l in out.splitlines() if " job job.json" in l and "--progress-json" in l
            and data in os.path.realpath(f"/proc/{l.split()[0]}/cwd" if os.path.exists(f"/proc/{l.split()[0]}") else "")]


class FaultTest(unittest.TestCase):
    def setUp(self):
        self.server = Server(extra=["--max-running", "1"])
        self.server.start()
        self.accepted = []

    def tearDown(self):
        self.server.close()

    def submit(self, job, files=None):
        r = self.server.submit(job, files)
        self.assertEqual(r.status, 201, r.body)
        self.accepted.append(r.json()["id"])
        return r.json()["id"]

    def restart(self):
        self.server.start()

    def check_store(self):
        """Integrity, every accepted job present, every stored result intact, nothing partial."""
        db = sqlite3.connect(os.path.join(self.server.data, "store.sqlite"))
        self.assertEqual(db.execute("PRAGMA integrity_check").fetchone()[0], "ok")
        db.close()
        for jid in self.accepted:
            r = self.server.get("/v1/jobs/" + jid)
            self.assertEqual(r.status, 200, f"accepted job {jid} lost")
        for j in self.server.get("/v1/jobs?limit=1000").json()["jobs"]:
            job_dir = os.path.join(self.server.data, "jobs", j["id"])
            if j["state"] != "done":
                self.assertEqual(self.server.get(f"/v1/jobs/{j['id']}/files").json()["files"], [])
                self.assertFalse(os.path.exists(os.path.join(job_dir, "results")), j["id"])
                continue
            for f in self.server.get(f"/v1/jobs/{j['id']}/files").json()["files"]:
                with open(os.path.join(job_dir, "results", f["name"]), "rb") as fh:
                    self.assertEqual(sha256(fh.read()), f["sha256"], f["name"])
        self.assertEqual(os.listdir(os.path.join(self.server.data, "incoming")), [])

    def wait_all_done(self):
        for jid in self.accepted:
            self.assertEqual(self.server.wait(jid)["state"], "done", jid)

    def post_raw(self, share):
        """POST the slow job on a raw socket, sending @share of its body; the open socket."""
        job, files = slow_job()
        body, ctype = multipart({"job": json.dumps(job)}, files)
        s = socket.create_connection(("127.0.0.1", self.server.port))
        s.sendall((f"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer {TOKEN}\r\n"
                   f"Content-Type: {ctype}\r\nContent-Length: {len(body)}\r\n\r\n").encode()
                  + body[: int(len(body) * share)])
        return s

    def test_kill9_during_upload(self):
        s = self.post_raw(0.5)
        time.sleep(0.3)
        self.server.kill9()
        s.close()
        self.restart()
        self.assertEqual(self.server.get("/v1/jobs").json()["jobs"], [])
        self.assertEqual(os.listdir(os.path.join(self.server.data, "jobs")), [])
        self.check_store()

    def test_kill9_while_storing_a_submission(self):
        # The whole body sent, the server killed while it checks and stores the job: without
        # a 201 the job may or may not exist, but nothing half-stored may remain.
        s = self.post_raw(1.0)
        time.sleep(0.05)
        self.server.kill9()
        s.close()
        self.restart()
        jobs = self.server.get("/v1/jobs").json()["jobs"]
        on_disk = sorted(os.listdir(os.path.join(self.server.data, "jobs")))
        self.assertEqual(sorted(j["id"] for j in jobs), on_disk)
        for j in jobs:
            self.accepted.append(j["id"])
        self.wait_all_done()
        self.check_store()

    def test_kill9_while_queued_and_running_then_restart(self):
        slow, files = slow_job()
        first = self.submit(slow, files)
        self.server.wait(first, states=("running",))
        for k in range(3):
            self.submit(cube_job(name=f"q{k}", at=(-5 + 3 * k, -5)))
        self.assertEqual(self.server.get(f"/v1/jobs/{self.accepted[1]}").json()["state"], "queued")
        self.server.kill9()
        time.sleep(0.5)
        self.assertEqual(job_processes(self.server.data), [], "a worker outlived the server")
        self.restart()
        self.wait_all_done()
        self.assertEqual(self.server.get(f"/v1/jobs/{first}").json()["attempts"], 2)
        self.check_store()

    def test_kill9_while_writing_results(self):
        slow, files = slow_job()
        jid = self.submit(slow, files)
        deadline = time.time() + 300
        while time.time() < deadline:
            j = self.server.get("/v1/jobs/" + jid).json()
            # Late in the job: the mesh stage, or the toolpath's renormalization just before it
            # (a slow poll may miss the short mesh stage of this part).
            if j["state"] == "running" and (j["stage"] == "mesh" or j["progress"] >= 0.7):
                break
            self.assertIn(j["state"], ("queued", "running"))
            time.sleep(0.02)
        # While it runs, nothing of it is visible.
        self.assertEqual(self.server.get(f"/v1/jobs/{jid}/files").json()["files"], [])
        self.assertEqual(self.server.get(f"/v1/jobs/{jid}/files/slow.stl").status, 404)
        self.server.kill9()
        self.restart()
        self.wait_all_done()
        self.check_store()

    def test_sigterm_drains_running_jobs(self):
        slow, files = slow_job()
        jid = self.submit(slow, files)
        self.server.wait(jid, states=("running",))
        queued = self.submit(cube_job(name="after", at=(-5, -5)))
        self.assertEqual(self.server.terminate(), 0)
        self.restart()
        self.assertEqual(self.server.get("/v1/jobs/" + jid).json()["state"], "done")
        self.assertEqual(self.server.get("/v1/jobs/" + jid).json()["attempts"], 1)
        # The queued one did not start during the drain; it runs now.
        self.assertEqual(self.server.wait(queued)["attempts"], 1)
        self.check_store()

    def test_sigterm_without_drain_time_requeues(self):
        self.server.close()
        self.server = Server(extra=["--max-running", "1", "--drain-seconds", "0"]).start()
        slow, files = slow_job()
        jid = self.submit(slow, files)
        self.server.wait(jid, states=("running",))
        self.assertEqual(self.server.terminate(), 0)
        db = sqlite3.connect(os.path.join(self.server.data, "store.sqlite"))
        self.assertEqual(db.execute("SELECT state FROM jobs WHERE id = ?", (jid,)).fetchone()[0], 0)
        db.close()
        self.restart()
        self.assertEqual(self.server.wait(jid)["state"], "done")
        self.assertEqual(self.server.get("/v1/jobs/" + jid).json()["attempts"], 2)
        self.check_store()


class FullDiskTest(unittest.TestCase):
    """The data folder on a 3 MiB tmpfs mounted in the server's own mount namespace."""

    def test_full_disk_fails_the_job_cleanly(self):
        probe = subprocess.run(["unshare", "--mount", "--propagation", "private", "true"],
                               capture_output=True)
        if probe.returncode != 0:
            self.skipTest("unshare --mount is not permitted here: " + probe.stderr.decode().strip())
        tmp = tempfile.mkdtemp(prefix="nuoffset_fulldisk_")
        try:
            mnt = os.path.join(tmp, "mnt")
            os.makedirs(mnt)
            tokens = os.path.join(tmp, "tokens")
            with open(tokens, "w") as f:
                f.write(TOKEN + "\n")
            script = (f"mount -t tmpfs -o size=3m tmpfs {mnt} && exec {os.path.abspath(CLI)} serve "
                      f"--data {mnt}/data --port 0 --token-file {tokens}")
            server = Server(token=False)
            server.token_file = None
            server.proc = None
            import re
            import threading
            server.proc = subprocess.Popen(["unshare", "--mount", "--propagation", "private", "sh", "-c", script],
                                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            while True:
                line = server.proc.stderr.readline()
                self.assertTrue(line, "server did not start")
                m = re.search(r"listening on http://[^:]+:(\d+)/", line)
                if m:
                    server.port = int(m.group(1))
                    break
            threading.Thread(target=lambda: [None for _ in server.proc.stderr], daemon=True).start()
            big = cube_job(voxel=0.002, file="big.stl")
            r = server.submit(big, files=[("big.stl", "big.stl", open(BIG, "rb").read())])
            self.assertEqual(r.status, 201, r.body)
            final = server.wait(r.json()["id"])
            self.assertEqual(final["state"], "failed")
            self.assertRegex(final["error"]["error"], r"^(cube\.(stl|vdb)|job_report\.json): .*(disk full|No space left)")
            self.assertNotIn(mnt, final["error"]["error"])
            self.assertEqual(server.get(f"/v1/jobs/{final['id']}/files").json()["files"], [])
            # The space is given back: a small job runs afterwards.
            small = cube_job(voxel=0.01)
            small["vdb"] = False
            r = server.submit(small)
            self.assertEqual(r.status, 201, r.body)
            self.assertEqual(server.wait(r.json()["id"])["state"], "done")
            # An upload larger than the free space is refused with 507, nothing stored.
            r = server.submit(cube_job(), files=[("cube.stl", "cube.stl", small_cube_stl() + b"\0" * (4 << 20))])
            self.assertEqual(r.status, 507, r.body)
            self.assertIn("No space left on device", r.json()["error"])
            server.proc.kill()
            server.proc.wait()
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main(verbosity=2)
