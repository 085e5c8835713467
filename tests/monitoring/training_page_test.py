#!/usr/bin/env python3
# Copyright 2026 The Lunar Lander Service Authors.
"""The training page (docker/prometheus/consoles/lander.html) shows data: a real lander-server,
a lander-train run with its metrics endpoint (stopped once scraped a few times), Debian's prometheus on loopback scraping
both (every second), then the page loaded in headless Debian chromium; every graph must have
drawn a line (an SVG path of several points) and none may report an error or no data.

Usage: training_page_test.py SOURCE_DIR LANDER_SERVER LANDER_TRAIN WORK_DIR [SCREENSHOT.png]
Every port is ephemeral (port 0): the server and the trainer print theirs, Prometheus's is
read from /proc, and the scrape targets reach Prometheus through a file_sd file.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                "python", "tests"))
from lander_test_server import DIE_WITH_PARENT, ServerProcess  # noqa: E402

PANELS = ["trainer-return", "trainer-steps", "trainer-policy-loss", "trainer-value-loss",
          "trainer-entropy", "server-envs", "server-steps", "server-latency"]
# Scrapes of the trainer (one a second) before it is stopped; docs/images/training-page.png was
# taken with LANDER_PAGE_SCRAPES=90 and ?range=300 (LANDER_PAGE_RANGE).
TRAINER_SCRAPES = int(os.environ.get("LANDER_PAGE_SCRAPES", "8"))
PAGE_RANGE = int(os.environ.get("LANDER_PAGE_RANGE", "300"))


def listening_port(pid, timeout=20.0):
    """The TCP port process `pid` listens on (from its socket inodes and /proc/net/tcp*)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        inodes = set()
        for fd in os.listdir(f"/proc/{pid}/fd"):
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            match = re.fullmatch(r"socket:\[(\d+)\]", target)
            if match:
                inodes.add(match.group(1))
        for table in ("/proc/net/tcp", "/proc/net/tcp6"):
            with open(table) as f:
                for line in f.readlines()[1:]:
                    fields = line.split()
                    if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                        return int(fields[1].split(":")[1], 16)
        time.sleep(0.1)
    raise RuntimeError(f"process {pid} is not listening after {timeout} s")


def api(prometheus, path, **params):
    url = f"http://{prometheus}{path}?{urllib.parse.urlencode(params)}"
    with urllib.request.urlopen(url, timeout=5) as response:
        return json.load(response)


def wait_until(what, predicate, timeout):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            sys.exit(f"FAIL: {what} within {timeout} s")
        time.sleep(0.5)


def start_prometheus(source, work):
    config = os.path.join(work, "prometheus.yml")
    with open(config, "w") as f:
        f.write(f"""
global: {{scrape_interval: 1s, scrape_timeout: 1s, evaluation_interval: 1s}}
scrape_configs:
  - job_name: lander-server
    file_sd_configs: [{{files: ["{work}/server.json"], refresh_interval: 1s}}]
  - job_name: lander-trainer
    file_sd_configs: [{{files: ["{work}/trainer.json"], refresh_interval: 1s}}]
""")
    consoles = os.path.join(source, "docker", "prometheus", "consoles")
    log = open(os.path.join(work, "prometheus.log"), "w")
    process = subprocess.Popen(
        DIE_WITH_PARENT + [
            "prometheus", f"--config.file={config}", f"--storage.tsdb.path={work}/tsdb",
            "--web.listen-address=127.0.0.1:0", f"--web.console.templates={consoles}",
            f"--web.console.libraries={consoles}"],
        stdout=log, stderr=subprocess.STDOUT)
    address = f"127.0.0.1:{listening_port(process.pid)}"
    # Prometheus listens before its storage is open and answers 503 until then.
    wait_until("Prometheus is ready", lambda: ready(address), 60)
    return process, address


def ready(prometheus):
    try:
        with urllib.request.urlopen(f"http://{prometheus}/-/ready", timeout=5) as response:
            return response.status == 200
    except urllib.error.HTTPError as error:
        if error.code == 503:
            return False
        raise


def write_targets(path, address):
    with open(path + ".tmp", "w") as f:
        json.dump([{"targets": [address]}], f)
    os.replace(path + ".tmp", path)  # Prometheus must never read half a file


def trainer_samples(prometheus):
    query = 'count_over_time(lander_trainer_value_loss{job="lander-trainer"}[10m])'
    result = api(prometheus, "/api/v1/query", query=query)["data"]["result"]
    return int(float(result[0]["value"][1])) if result else 0


def train(trainer_binary, server, work, prometheus):
    """Trains (with a budget it will not reach) until Prometheus has scraped the trainer
    TRAINER_SCRAPES times with losses in, then stops it as Ctrl-C would."""
    process = subprocess.Popen(
        DIE_WITH_PARENT + [
            trainer_binary, "train", "--server", server.address, "--steps", "5000000",
            "--no-stop-when-solved", "--metrics", "127.0.0.1:0", "--output", f"{work}/run"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        for line in process.stderr:
            match = re.search(r"metrics http://(\S+)/metrics", line)
            if match:
                write_targets(os.path.join(work, "trainer.json"), match.group(1))
                break
        else:
            sys.exit("FAIL: lander-train printed no metrics address")
        log = []  # drained, so that a full pipe never blocks the trainer
        threading.Thread(target=lambda: log.extend(process.stderr), daemon=True).start()
        def scraped():
            if process.poll() is not None:
                sys.exit(f"FAIL: lander-train exited {process.returncode}: "
                         f"{''.join(log)[-2000:]}")
            return trainer_samples(prometheus) >= TRAINER_SCRAPES

        wait_until(f"Prometheus scrapes the trainer {TRAINER_SCRAPES} times", scraped,
                   60 + 2 * TRAINER_SCRAPES)
        process.send_signal(signal.SIGINT)
        process.wait(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def load_page(url, work, screenshot=None):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        sys.exit("FAIL: chromium is not installed (scripts/install-deps.sh installs it)")
    base = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
            "--no-first-run", f"--user-data-dir={work}/chromium", "--window-size=1300,1420",
            "--hide-scrollbars", "--virtual-time-budget=15000"]
    dom = subprocess.run(base + ["--dump-dom", url], capture_output=True, text=True,
                         timeout=120).stdout
    if screenshot:
        subprocess.run(base + [f"--screenshot={screenshot}", url], capture_output=True,
                       timeout=120, check=True)
    return dom


def check_panels(dom):
    failures = []
    for panel in PANELS:
        start = dom.find(f'id="{panel}"')
        if start < 0:
            failures.append(f"{panel}: not on the page")
            continue
        end = min([i for i in (dom.find(f'id="{p}"', start + 1) for p in PANELS) if i > 0] +
                  [dom.find("</body>", start)])
        html = dom[start:end]
        lines = [d for d in re.findall(r'<path[^>]*\sd="([^"]*)"', html) if d.count("L") >= 2]
        if "prom_graph_error" in html or not lines:
            error = re.search(r'prom_graph_error">([^<]*)', html)
            failures.append(f"{panel}: {error.group(1) if error else 'no line drawn'}")
        else:
            print(f"{panel}: {len(lines)} line(s), {max(d.count('L') for d in lines) + 1} points")
    return failures


def main():
    source, server_binary, trainer_binary, work = sys.argv[1:5]
    screenshot = sys.argv[5] if len(sys.argv) > 5 else None
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    server = ServerProcess(binary=server_binary)
    prometheus = None
    try:
        write_targets(os.path.join(work, "server.json"), server.metrics_address)
        prometheus, prom = start_prometheus(source, work)
        wait_until("Prometheus scrapes the server", lambda: api(
            prom, "/api/v1/query", query='up{job="lander-server"}')["data"]["result"], 60)
        train(trainer_binary, server, work, prom)
        dom = load_page(f"http://{prom}/consoles/lander.html?range={PAGE_RANGE}", work, screenshot)
        failures = check_panels(dom)
    finally:
        server.stop()
        if prometheus is not None:
            prometheus.terminate()
            prometheus.wait(timeout=30)
    if failures:
        sys.exit("FAIL: " + "; ".join(failures))
    print("training page: every graph has data")


if __name__ == "__main__":
    main()
