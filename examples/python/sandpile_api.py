"""A small client of the sandpile job server for pandas (docs/python.md).

Standard library and pandas only. Every call raises SandpileError with the server's problem
document (its detail and, for an invalid spec or sweep, each field's path, value and allowed
range) when the server refuses a request, and with the real cause when it cannot be reached.

    import sandpile_api as sp
    server = sp.Server("http://127.0.0.1:8080")
    sweep = server.submit_sweep(request)            # POST /sweeps
    server.wait_sweep(sweep["sweepID"])             # progress lines on stderr
    table = server.sweep_table(sweep["sweepID"])    # one row per grid point
"""
import io
import json
import os
import sys
import time
import urllib.error
import urllib.parse
import urllib.request

import pandas as pd

FINAL = ("successful", "failed", "dismissed")


class SandpileError(RuntimeError):
    """A refused request (status and the problem document) or an unreachable server."""

    def __init__(self, message, status=None, problem=None):
        super().__init__(message)
        self.status = status
        self.problem = problem or {}


def _problem_message(status, body):
    try:
        doc = json.loads(body)
    except ValueError:
        return f"HTTP {status}: {body[:200]!r}", {}
    detail = doc.get("detail") or doc.get("title") or ""
    lines = [f"HTTP {status}: {detail}"]
    for e in doc.get("errors", []):
        path, value, allowed = e.get("path") or "(body)", str(e.get("value")), str(e.get("allowed"))
        if allowed.startswith("unknown field"):  # "unknown field; did you mean ...? allowed keys: ..."
            lines.append(f"  {path}: unknown field (value {value}){allowed[len('unknown field'):]}")
        elif value and value in detail:  # a malformed body's message, said once
            lines.append(f"  {path}: allowed {allowed}")
        else:
            lines.append(f"  {path}: value {value}; allowed {allowed}")
    return "\n".join(lines), doc


class Server:
    """The server at url (default $SANDPILE_SERVER, else http://127.0.0.1:8080), with the
    bearer token (default $SANDPILE_TOKEN) when it has one."""

    def __init__(self, url=None, token=None, timeout=30.0):
        self.url = (url or os.environ.get("SANDPILE_SERVER") or "http://127.0.0.1:8080").rstrip("/")
        self.token = token if token is not None else os.environ.get("SANDPILE_TOKEN")
        self.timeout = timeout

    # ---- HTTP --------------------------------------------------------------------------
    def request(self, method, path, body=None, params=None):
        """The body of the answer as text; SandpileError for a 4xx/5xx or no answer."""
        url = self.url + path
        if params:
            url += ("&" if "?" in url else "?") + urllib.parse.urlencode(params)
        data = None
        headers = {"Accept": "application/json, text/csv, */*"}
        if body is not None:
            data = json.dumps(body).encode()
            headers["Content-Type"] = "application/json"
        if self.token:
            headers["Authorization"] = "Bearer " + self.token
        req = urllib.request.Request(url, data=data, method=method, headers=headers)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as answer:
                return answer.read().decode()
        except urllib.error.HTTPError as e:
            message, doc = _problem_message(e.code, e.read().decode(errors="replace"))
            raise SandpileError(f"{method} {path}: {message}", e.code, doc) from None
        except urllib.error.URLError as e:
            raise SandpileError(f"cannot reach the server at {self.url}: {e.reason}") from None

    def get_json(self, path, params=None):
        return json.loads(self.request("GET", path, params=params))

    def get_csv(self, path, params=None):
        """A CSV output as a DataFrame; its '# units:' line is a comment."""
        return pd.read_csv(io.StringIO(self.request("GET", path, params=params)), comment="#")

    # ---- jobs and sweeps ---------------------------------------------------------------
    def submit_job(self, spec):
        return json.loads(self.request("POST", "/jobs", body=spec))

    def submit_sweep(self, request, dry_run=False):
        """POST /sweeps: the sweep's status document, or with dry_run its plan and estimate."""
        params = {"dry_run": "true"} if dry_run else None
        return json.loads(self.request("POST", "/sweeps", body=request, params=params))

    def wait(self, path, timeout=3600.0, interval=0.5, progress=sys.stderr):
        """Polls path (/jobs/ID or /sweeps/ID) until its status is final; one progress line
        per change to `progress` (None: quiet). Returns the final status document."""
        deadline = time.monotonic() + timeout
        last = None
        while True:
            doc = self.get_json(path)
            line = f"{path}: {doc['status']} {doc.get('progress', 0)}%"
            if doc.get("eta_seconds") is not None and doc["status"] not in FINAL:
                line += f", about {doc['eta_seconds']:.0f} s left"
            if progress is not None and line != last:
                print(line, file=progress, flush=True)
                last = line
            if doc["status"] in FINAL:
                return doc
            if time.monotonic() > deadline:
                raise SandpileError(f"{path} is still {doc['status']} after {timeout:.0f} s")
            time.sleep(interval)

    def wait_job(self, job_id, **kw):
        return self.wait("/jobs/" + job_id, **kw)

    def wait_sweep(self, sweep_id, **kw):
        return self.wait("/sweeps/" + sweep_id, **kw)

    def sweep_children(self, sweep_id):
        """The child jobs' status documents (every page of GET /jobs?sweep=ID)."""
        jobs, params = [], {"sweep": sweep_id, "limit": 100}
        while True:
            page = self.get_json("/jobs", params)
            jobs += page["jobs"]
            nxt = [link for link in page.get("links", []) if link.get("rel") == "next"]
            if not nxt:
                return jobs
            params = dict(urllib.parse.parse_qsl(urllib.parse.urlsplit(nxt[0]["href"]).query))

    # ---- outputs as DataFrames ---------------------------------------------------------
    def sweep_table(self, sweep_id):
        """GET /sweeps/ID/results?format=csv: one row per grid point, a column per axis."""
        return self.get_csv(f"/sweeps/{sweep_id}/results", {"format": "csv"})

    def results(self, job_id):
        """A job's results.json flattened by json_normalize into one row
        (alpha.value, alpha.stderr, T_a, contact.dt_stable, ...)."""
        return pd.json_normalize(self.get_json(f"/jobs/{job_id}/results"))

    def series(self, job_id, channels=None):
        params = {"channels": ",".join(channels)} if channels else None
        return self.get_csv(f"/jobs/{job_id}/series", params)

    def spectrum(self, job_id):
        return self.get_csv(f"/jobs/{job_id}/spectrum")
