#!/usr/bin/env python3
"""Example robot driver for `skillseg serve` (protocol: ../PROTOCOL.md).

Creates a session and streams samples to it as newline-delimited JSON in one chunked POST:
the rows of a CSV v1 file at their own pace (or faster), or, without a file, a synthetic
demonstration (move down, press with 20 N, move up). Standard library only.

    python3 robot_client.py --url 'http://127.0.0.1:8080/?token=TOKEN' [--speed 1] [FILE.csv]

The token is the one `skillseg serve` printed: in the URL as printed, with --token, or in the
environment as SKILLSEG_TOKEN. An https URL is checked against the system's certificates, or
against --cafile (e.g. a self-signed certificate of the server).
"""

import argparse
import csv
import http.client
import json
import math
import os
import ssl
import sys
import time
import urllib.parse


def samples_from_csv(path):
    """Yields protocol samples from a CSV v1 file (the label column, if any, is ignored)."""
    with open(path, newline="") as file:
        for row in csv.DictReader(file):
            number = lambda name: float(row[name])
            yield {
                "time": number("time"),
                "position": [number("pos_x"), number("pos_y"), number("pos_z")],
                "orientation": [number("quat_w"), number("quat_x"), number("quat_y"), number("quat_z")],
                "force": [number("force_x"), number("force_y"), number("force_z")],
                "torque": [number("torque_x"), number("torque_y"), number("torque_z")],
                "gripper_width": number("gripper_width"),
                "gripper_state": int(float(row["gripper_state"])),
            }


def synthetic_samples(rate=100.0, duration=8.0):
    """A press: free motion down to a surface, 20 N for two seconds, and back up."""
    for i in range(int(rate * duration)):
        t = i / rate
        pressing = 3.0 <= t < 5.0
        z = 0.25 - 0.05 * min(t, 3.0) / 3.0 if t < 5.0 else 0.20 + 0.05 * (t - 5.0) / 3.0
        yield {
            "time": t,
            "position": [0.45, 0.0, z],
            "orientation": [0.0, 1.0, 0.0, 0.0],
            "force": [0.0, 0.0, -20.0 * math.sin(math.pi * (t - 3.0) / 2.0) if pressing else 0.0],
            "torque": [0.0, 0.0, 0.0],
            "gripper_width": 0.085,
            "gripper_state": -1,
        }


def paced_lines(samples, speed):
    """Yields protocol lines, sleeping so that samples leave at `speed` times their own pace."""
    started = time.monotonic()
    first = None
    for sample in samples:
        first = sample["time"] if first is None else first
        delay = (sample["time"] - first) / speed - (time.monotonic() - started)
        if delay > 0:
            time.sleep(delay)
        yield (json.dumps(sample) + "\n").encode()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", nargs="?", help="CSV v1 demonstration; a synthetic press without")
    parser.add_argument("--url", default="http://127.0.0.1:8080",
                        help="the server, e.g. the URL it printed (with ?token=...)")
    parser.add_argument("--token", help="the server's token (default: from the URL or $SKILLSEG_TOKEN)")
    parser.add_argument("--cafile", help="PEM certificate(s) to trust for an https URL")
    parser.add_argument("--speed", type=float, default=1.0, help="times real time")
    args = parser.parse_args()
    url = urllib.parse.urlsplit(args.url)
    token = (args.token or urllib.parse.parse_qs(url.query).get("token", [None])[0]
             or os.environ.get("SKILLSEG_TOKEN"))
    if url.scheme == "https":
        context = ssl.create_default_context(cafile=args.cafile)
        connection = http.client.HTTPSConnection(url.hostname, url.port or 443, timeout=60,
                                                 context=context)
    elif url.scheme == "http":
        connection = http.client.HTTPConnection(url.hostname, url.port or 80, timeout=60)
    else:
        sys.exit(f"--url {args.url}: not an http or https URL")
    # Every request shows the token; the Host header (http.client sends the URL's) must be a
    # name the server answers to.
    auth = {"authorization": f"Bearer {token}"} if token else {}
    server = f"{url.scheme}://{url.netloc}"

    connection.request("POST", "/api/sessions", body=json.dumps({"name": "robot driver"}),
                       headers={"content-type": "application/json", **auth})
    response = connection.getresponse()
    created = json.loads(response.read() or b"null")
    if response.status == 401:
        sys.exit(f"the server wants its token: pass the URL it printed, or --token ({created})")
    if response.status != 201:
        sys.exit(f"cannot create a session: {response.status} {created}")
    session = created["id"]
    print(f"streaming into {server}/#{session}", flush=True)

    samples = samples_from_csv(args.file) if args.file else synthetic_samples()
    connection.request("POST", f"/api/sessions/{session}/stream",
                       body=paced_lines(samples, args.speed), encode_chunked=True,
                       headers={"content-type": "application/x-ndjson", **auth})
    response = connection.getresponse()
    summary = json.loads(response.read())
    print(json.dumps(summary))
    if response.status != 200:
        sys.exit(1)


if __name__ == "__main__":
    main()
