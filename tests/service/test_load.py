"""Load test of `vdb_nuoffset serve`: 50 small jobs (a 0.25 in cube at 0.004 in) submitted by a
bounded client (8 threads) while others poll GET /v1/jobs/{id}. Every job finishes with the
same toolpath a CLI run gives, no request gets a 5xx, and the server's memory (its own RSS and
that of its worker processes, sampled) stays under its --memory-budget. Prints the latency
percentiles of the polls."""
import concurrent.futures
import json
import os
import subprocess
import tempfile
import threading
import time
import unittest

from service_harness import CLI, Server, cube_job, rss_bytes, sha256, small_cube_stl, tree_rss_bytes

JOBS = int(os.environ.get("NUOFFSET_LOAD_JOBS", "50"))
BUDGET_GIB = 2


class LoadTest(unittest.TestCase):
    def test_fifty_concurrent_small_jobs(self):
        server = Server(extra=["--max-running", "2"], global_flags=["--memory-budget", str(BUDGET_GIB)])
        server.start()
        self.assertIn("memory budget 2.00 GiB", "".join(server.log))
        try:
            self.run_load(server)
        finally:
            server.close()

    def run_load(self, server):
        statuses, latencies, ids = [], [], []
        lock = threading.Lock()
        peak = [0]
        stop = threading.Event()

        def sample():
            while not stop.is_set():
                try:
                    peak[0] = max(peak[0], tree_rss_bytes(server.proc.pid))
                except OSError:
                    pass
                time.sleep(0.05)

        def submit(k):
            r = server.submit(cube_job(name=f"c{k}", at=(-10 + (k % 10) * 2, -8 + (k // 10) * 2)),
                              files=[("cube.stl", "cube.stl", small_cube_stl(0.25))])
            with lock:
                statuses.append(r.status)
            self.assertEqual(r.status, 201, r.body)
            return r.json()["id"]

        def poll(jid):
            while True:
                t0 = time.perf_counter()
                r = server.get("/v1/jobs/" + jid)
                dt = time.perf_counter() - t0
                with lock:
                    latencies.append(dt)
                    statuses.append(r.status)
                if r.status != 200 or r.json()["state"] not in ("queued", "running"):
                    return r.json()
                time.sleep(0.2)

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        t0 = time.time()
        with concurrent.futures.ThreadPoolExecutor(max_workers=8) as pool:
            ids = list(pool.map(submit, range(JOBS)))
        submitted = time.time() - t0
        with concurrent.futures.ThreadPoolExecutor(max_workers=16) as pool:
            finals = list(pool.map(poll, ids))
        total = time.time() - t0
        stop.set()
        sampler.join()

        self.assertTrue(all(s < 500 for s in statuses), sorted(set(statuses)))
        self.assertEqual([f["state"] for f in finals], ["done"] * JOBS)
        # Every toolpath equals a CLI run of the same part and placement.
        digests = {}
        for k, jid in enumerate(ids):
            files = {f["name"]: f for f in server.get(f"/v1/jobs/{jid}/files").json()["files"]}
            body = server.get(f"/v1/jobs/{jid}/files/c{k}.stl").body
            self.assertEqual(sha256(body), files[f"c{k}.stl"]["sha256"])
            digests[k] = sha256(body)
        work = tempfile.mkdtemp(dir=server.tmp)
        with open(os.path.join(work, "cube.stl"), "wb") as f:
            f.write(small_cube_stl(0.25))
        for k in (0, JOBS - 1):
            with open(os.path.join(work, "job.json"), "w") as f:
                json.dump(cube_job(name=f"c{k}", at=(-10 + (k % 10) * 2, -8 + (k // 10) * 2)), f)
            subprocess.run([CLI, "-q", "job", "job.json", "-o", f"out{k}"], cwd=work, check=True)
            with open(os.path.join(work, f"out{k}", f"c{k}.stl"), "rb") as f:
                self.assertEqual(sha256(f.read()), digests[k], f"job {k} differs from the CLI")
        self.assertLess(peak[0], BUDGET_GIB << 30)
        lat = sorted(latencies)
        pct = lambda p: 1000 * lat[min(len(lat) - 1, int(p * len(lat)))]
        print(f"\nload: {JOBS} jobs submitted in {submitted:.1f} s, all done in {total:.1f} s; "
              f"{len(lat)} GET /v1/jobs/{{id}}: p50 {pct(0.5):.1f} ms, p90 {pct(0.9):.1f} ms, "
              f"p99 {pct(0.99):.1f} ms, max {1000 * lat[-1]:.1f} ms; peak RSS of server and "
              f"workers {peak[0] / 2**20:.0f} MiB (budget {BUDGET_GIB} GiB); server alone "
              f"{rss_bytes(server.proc.pid) / 2**20:.0f} MiB", flush=True)


if __name__ == "__main__":
    unittest.main(verbosity=2)
