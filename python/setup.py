# Copyright 2026 The Lunar Lander Service Authors.
"""The metadata is in pyproject.toml; this adds the version (from lander_client/__init__.py,
its one source), the package and the generated protobuf module. lander_client/lander_pb2.py is made from ../proto/lander/v1/lander.proto by
`protoc --python_out` (Debian's protobuf-compiler) when the wheel or the sdist is built, and
is never committed. An sdist carries the generated module, so building a wheel from it needs
no protoc; a wheel carries it too, so installing needs nothing but the dependencies.

Environment: PROTOC (the protoc to run, default: protoc on PATH), LANDER_PROTO_DIR (the folder
holding lander/v1/lander.proto, default: ../proto beside this file).
"""

import os
import pathlib
import re
import shutil
import subprocess
import tempfile

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

HERE = pathlib.Path(__file__).resolve().parent
PROTO_FILE = "lander/v1/lander.proto"
PB2 = "lander_pb2.py"


def _proto_dir():
    candidates = [os.environ.get("LANDER_PROTO_DIR"), HERE.parent / "proto", HERE / "proto"]
    for candidate in candidates:
        if candidate and (pathlib.Path(candidate) / PROTO_FILE).is_file():
            return pathlib.Path(candidate)
    raise SystemExit(f"lander_client: cannot find {PROTO_FILE}; set LANDER_PROTO_DIR to the "
                     "folder that holds it (the repository's proto/)")


def generate_pb2(package_dir):
    """Puts lander_pb2.py into `package_dir`: the one shipped in an sdist when this tree is
    one (it has PKG-INFO and the module), else protoc's output from lander.proto."""
    shipped = HERE / "lander_client" / PB2
    if (HERE / "PKG-INFO").is_file() and shipped.is_file():
        if shipped.resolve() != (pathlib.Path(package_dir) / PB2).resolve():
            shutil.copyfile(shipped, pathlib.Path(package_dir) / PB2)
        return
    protoc = os.environ.get("PROTOC") or shutil.which("protoc")
    if not protoc:
        raise SystemExit("lander_client: protoc not found; install Debian's protobuf-compiler "
                         "or set PROTOC (or build from the sdist, which needs none)")
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([protoc, f"-I{_proto_dir()}", f"--python_out={out}", PROTO_FILE],
                       check=True)
        # The module keeps the registered file name lander/v1/lander.proto; it imports only
        # google.protobuf, so it can live anywhere.
        shutil.copyfile(pathlib.Path(out) / "lander/v1/lander_pb2.py",
                        pathlib.Path(package_dir) / PB2)


class BuildWithStubs(build_py):
    def run(self):
        super().run()
        target = pathlib.Path(self.build_lib) / "lander_client"
        target.mkdir(parents=True, exist_ok=True)
        generate_pb2(target)


class SdistWithStubs(sdist):
    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        generate_pb2(pathlib.Path(base_dir) / "lander_client")


def version():
    text = (HERE / "lander_client" / "__init__.py").read_text()
    return re.search(r'^__version__ = "([^"]+)"$', text, re.M).group(1)


setup(version=version(), packages=["lander_client"], package_data={"lander_client": ["py.typed"]},
      cmdclass={"build_py": BuildWithStubs, "sdist": SdistWithStubs})
