"""Start and stop a real `vdb_nuoffset serve` for the service tests; HTTP helpers on the
standard library only (an independent client: urllib, a hand-built multipart body)."""
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request
import uuid

SOURCE = os.environ.get("NUOFFSET_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
CLI = os.path.abspath(os.environ.get("NUOFFSET_CLI", os.path.join(SOURCE, "build", "vdb_nuoffset")))
CUBE = os.path.join(SOURCE, "assets", "demo", "cube_1in.stl")
TOKEN = "test-token-0123456789abcdef"


def small_cube_stl(size=0.25):
    """A binary STL cube of side @size (inches), written by hand (independent of our writer)."""
    import struct
    s = size
    v = [(0, 0, 0), (s, 0, 0), (s, s, 0), (0, s, 0), (0, 0, s), (s, 0, s), (s, s, s), (0, s, s)]
    faces = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
             (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]
    out = bytearray(b"small cube".ljust(80, b" "))
    out += struct.pack("<I", len(faces))
    for f in faces:
        out += struct.pack("<3f", 0, 0, 0)
        for i in f:
            out += struct.pack("<3f", *v[i])
        out += b"\0\0"
    return bytes(out)


def cube_job(name="cube", at=(3, 2), voxel=0.004, layers=False, file="cube.stl"):
    job = {"machine": "viper-pro-like", "output": "out", "voxel": voxel,
           "parts": [{"file": file, "at": list(at), "name": name}]}
    if layers:
        job["layers"] = {"file": "platform.cli", "thickness": 0.02}
    return job


def multipart(fields, files):
    """fields: {name: str}; files: [(field, filename, bytes)] -> (body, content type)."""
    boundary = "----nuoffset" + uuid.uuid4().hex
    out = bytearray()
    for name, value in fields.items():
        out += (f"--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"; "
                f"filename=\"job.json\"\r\nContent-Type: application/json\r\n\r\n").encode()
        out += value.encode() if isinstance(value, str) else value
        out += b"\r\n"
    for field, filename, data in files:
        out += (f"--{boundary}\r\nContent-Disposition: form-data; name=\"{field}\"; "
                f"filename=\"{filename}\"\r\nContent-Type: application/octet-stream\r\n\r\n").encode("latin-1")
        out += data + b"\r\n"
    out += f"--{boundary}--\r\n".encode()
    return bytes(out), "multipart/form-data; boundary=" + boundary


class Response:
    def __init__(self, status, headers, body):
        self.status, self.headers, self.body = status, headers, body

    def json(self):
        return json.loads(self.body)


class Server:
    """One server process on a data folder; restartable (the folder stays)."""

    def __init__(self, data=None, token=True, extra=(), env=None, global_flags=()):
        self.tmp = tempfile.mkdtemp(prefix="nuoffset_service_")
        self.data = data or os.path.join(self.tmp, "data")
        self.token_file = None
        if token:
            self.token_file = os.path.join(self.tmp, "tokens")
            with open(self.token_file, "w") as f:
                f.write("# tokens\n" + TOKEN + "\n")
        self.extra = list(extra)
        self.global_flags = list(global_flags)
        self.env = env
        self.proc = None
        self.port = None
        self.log = []

    def start(self, timeout=20):
        cmd = [CLI] + self.global_flags + ["serve", "--data", self.data, "--port", "0"] + self.extra
        if self.token_file:
            cmd += ["--token-file", self.token_file]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                     env=self.env)
        deadline = time.time() + timeout
        while time.time() < deadline:
            line = self.proc.stderr.readline()
            if not line:
                raise RuntimeError("server exited: " + "".join(self.log))
            self.log.append(line)
            m = re.search(r"listening on http://[^:]+:(\d+)/", line)
            if m:
                self.port = int(m.group(1))
                threading.Thread(target=self._drain_log, daemon=True).start()
                return self
        raise RuntimeError("server did not start")

    def _drain_log(self):
        for line in self.proc.stderr:
            self.log.append(line)

    def kill9(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()

    def terminate(self, timeout=120):
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout)

    def close(self):
        if self.proc and self.proc.poll() is None:
            self.kill9()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def request(self, method, path, body=None, headers=None, token=TOKEN, timeout=60):
        h = dict(headers or {})
        if token:
            h["Authorization"] = "Bearer " + token
        req = urllib.request.Request(f"http://127.0.0.1:{self.port}{path}", data=body,
                                     method=method, headers=h)
        try:
            with urllib.request.urlopen(req, timeout=timeout) as r:
                return Response(r.status, dict(r.headers), r.read())
        except urllib.error.HTTPError as e:
            return Response(e.code, dict(e.headers), e.read())

    def get(self, path, **kw):
        return self.request("GET", path, **kw)

    def submit(self, job, files=None, token=TOKEN, job_text=None):
        if files is None:
            files = [("cube.stl", "cube.stl", small_cube_stl())]
        body, ctype = multipart({"job": job_text if job_text is not None else json.dumps(job)}, files)
        return self.request("POST", "/v1/jobs", body, {"Content-Type": ctype}, token=token)

    def wait(self, job_id, states=("done", "failed", "cancelled"), timeout=300):
        deadline = time.time() + timeout
        while time.time() < deadline:
            r = self.get("/v1/jobs/" + job_id)
            if r.status == 200 and r.json()["state"] in states:
                return r.json()
            time.sleep(0.1)
        raise AssertionError(f"job {job_id} did not reach {states}: {self.get('/v1/jobs/' + job_id).body}")


def sha256(data):
    return hashlib.sha256(data).hexdigest()


def tree_rss_bytes(pid):
    """RSS of @pid and of its children (the workers, started by any of its threads)."""
    total = rss_bytes(pid)
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{task}/children") as f:
                children = f.read().split()
        except OSError:
            continue
        for c in children:
            try:
                total += rss_bytes(int(c))
            except OSError:
                pass
    return total


def rss_bytes(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def read_stl_triangles(data):
    """Triangles of a binary STL (count from the header, checked against the size)."""
    import struct
    n = struct.unpack_from("<I", data, 80)[0]
    assert len(data) == 84 + 50 * n, "binary STL size does not match its count"
    return n
