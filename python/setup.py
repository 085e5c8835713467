# Copyright 2026 The Lunar Lander Service Authors.
"""Builds the lander_client package. The protobuf module lander_client/lander_pb2.py is
generated here from ../proto/lander/v1/lander.proto by `protoc --python_out` (Debian's
protobuf-compiler); it is never committed. Installs offline with Debian's packages:

    /usr/bin/python3 -m venv --system-site-packages .venv
    .venv/bin/pip install --no-build-isolation ./python

Environment: PROTOC (the protoc to run, default: protoc on PATH), LANDER_PROTO_DIR (the folder
holding lander/v1/lander.proto, default: ../proto beside this file).
"""

import os
import pathlib
import shutil
import subprocess
import tempfile

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).resolve().parent
PROTO_FILE = "lander/v1/lander.proto"


def _proto_dir():
    candidates = [os.environ.get("LANDER_PROTO_DIR"), HERE.parent / "proto", HERE / "proto"]
    for candidate in candidates:
        if candidate and (pathlib.Path(candidate) / PROTO_FILE).is_file():
            return pathlib.Path(candidate)
    raise SystemExit(f"lander_client: cannot find {PROTO_FILE}; set LANDER_PROTO_DIR to the "
                     "folder that holds it (the repository's proto/)")


def generate_pb2(package_dir):
    """Runs protoc on lander.proto and puts lander_pb2.py into `package_dir`."""
    protoc = os.environ.get("PROTOC") or shutil.which("protoc")
    if not protoc:
        raise SystemExit("lander_client: protoc not found; install Debian's protobuf-compiler "
                         "or set PROTOC")
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([protoc, f"-I{_proto_dir()}", f"--python_out={out}", PROTO_FILE],
                       check=True)
        # The module keeps the registered file name lander/v1/lander.proto; it imports only
        # google.protobuf, so it can live anywhere.
        shutil.copyfile(pathlib.Path(out) / "lander/v1/lander_pb2.py",
                        pathlib.Path(package_dir) / "lander_pb2.py")


class BuildWithStubs(build_py):
    def run(self):
        super().run()
        target = pathlib.Path(self.build_lib) / "lander_client"
        target.mkdir(parents=True, exist_ok=True)
        generate_pb2(target)


setup(
    name="lander-client",
    version="0.1.0",
    description="Gymnasium-compatible vector env client for lander-server (LunarLander-v3 over gRPC)",
    packages=["lander_client"],
    python_requires=">=3.9",
    # Debian packages (python3-grpcio, python3-protobuf, python3-numpy) provide these; pip
    # sees them through --system-site-packages and downloads nothing.
    install_requires=["grpcio", "protobuf", "numpy"],
    cmdclass={"build_py": BuildWithStubs},
)
