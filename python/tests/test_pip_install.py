# Copyright 2026 The Lunar Lander Service Authors.
"""The package Python users install: an sdist built from the source tree (protoc generates
lander_pb2.py into it), a wheel built from that sdist offline on a PATH without protoc
(`pip wheel --no-build-isolation --no-deps`), the wheel installed into a new venv (Debian's
python3-venv with --system-site-packages, where grpcio, protobuf and numpy come from Debian;
PIP_NO_INDEX: nothing is downloaded), then `python -m lander_client` from that venv plays 3
episodes against a real lander-server. Also: the source tree installs directly, as before."""

import email.parser
import os
import shutil
import subprocess
import tempfile
import unittest
import zipfile

from lander_test_server import ServerProcess

SOURCE = os.environ.get("LANDER_PYTHON_SOURCE",
                        os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
VERSION_LINE = '__version__ = "'


def package_version():
    with open(os.path.join(SOURCE, "lander_client", "__init__.py")) as f:
        line = next(l for l in f if l.startswith(VERSION_LINE))
    return line[len(VERSION_LINE):].rstrip().rstrip('"')


def path_without_protoc():
    dirs = [d for d in os.environ.get("PATH", "").split(os.pathsep)
            if d and not os.path.exists(os.path.join(d, "protoc"))]
    return os.pathsep.join(dirs)


def copy_sources(tmp):
    """python/ and proto/ copied, so that the builds write nothing into the source tree."""
    shutil.copytree(SOURCE, os.path.join(tmp, "python"),
                    ignore=shutil.ignore_patterns("build", "dist", "*.egg-info", "__pycache__",
                                                  "lander_pb2.py", "tests", "examples"))
    shutil.copytree(os.path.join(SOURCE, "..", "proto"), os.path.join(tmp, "proto"))


class PipInstallTest(unittest.TestCase):

    def setUp(self):
        self.tmp = tempfile.mkdtemp()
        self.addCleanup(shutil.rmtree, self.tmp)
        self.env = dict(os.environ, PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1",
                        PATH=path_without_protoc())
        self.env.pop("PYTHONPATH", None)  # only the venv's own site-packages
        self.env.pop("PROTOC", None)
        self.assertIsNone(shutil.which("protoc", path=self.env["PATH"]))

    def run_ok(self, argv, **kwargs):
        kwargs.setdefault("cwd", self.tmp)
        result = subprocess.run(argv, capture_output=True, text=True, **kwargs)
        self.assertEqual(result.returncode, 0, f"{argv}: {result.stdout}\n{result.stderr}")
        return result.stdout

    def make_venv(self, name):
        venv = os.path.join(self.tmp, name)
        self.run_ok(["/usr/bin/python3", "-m", "venv", "--system-site-packages", venv])
        return venv

    def play(self, venv):
        server = ServerProcess()
        try:
            out = self.run_ok([os.path.join(venv, "bin", "python"), "-m", "lander_client",
                               "--address", server.address, "--episodes", "3"],
                              env=self.env, timeout=120)
            where = self.run_ok([os.path.join(venv, "bin", "python"), "-c",
                                 "import lander_client; print(lander_client.__file__)"],
                                env=self.env)
        finally:
            server.stop()
        self.assertTrue(where.startswith(venv), where)
        self.assertEqual(out.count("episode "), 3, out)
        self.assertIn(f"lander_client {package_version()}: 3 episodes", out)

    def test_sdist_then_wheel_without_protoc_then_install(self):
        copy_sources(self.tmp)
        dist = os.path.join(self.tmp, "dist")
        # The sdist is the one step that needs protoc (the build tree's, via PROTOC).
        self.run_ok(["/usr/bin/python3", "setup.py", "-q", "sdist", "--dist-dir", dist],
                    cwd=os.path.join(self.tmp, "python"),
                    env=dict(self.env, PROTOC=os.environ["PROTOC"]))
        version = package_version()
        sdist = os.path.join(dist, f"lander-client-{version}.tar.gz")
        self.assertTrue(os.path.isfile(sdist), os.listdir(dist))
        shutil.rmtree(os.path.join(self.tmp, "proto"))  # the wheel must come from the sdist
        self.run_ok(["/usr/bin/python3", "-m", "pip", "wheel", "--no-build-isolation",
                     "--no-deps", "--wheel-dir", dist, sdist], env=self.env)
        wheel = os.path.join(dist, f"lander_client-{version}-py3-none-any.whl")
        with zipfile.ZipFile(wheel) as archive:
            names = set(archive.namelist())
            metadata = email.parser.Parser().parsestr(
                archive.read(f"lander_client-{version}.dist-info/METADATA").decode())
        self.assertIn("lander_client/lander_pb2.py", names)
        self.assertIn("lander_client/py.typed", names)
        self.assertEqual(metadata["Version"], version)
        # "grpcio (>=1.51)" in setuptools 66's METADATA, "grpcio>=1.51" in newer ones.
        requires = [r.replace(" (", "").replace(")", "").replace(" ", "")
                    for r in metadata.get_all("Requires-Dist")]
        for pin in ("grpcio>=1.51", "protobuf>=4.21", "numpy>=1.24"):
            self.assertIn(pin, requires)
        self.assertTrue(any(r.startswith("gymnasium>=1.0;extra==") for r in requires))
        self.assertTrue(any(r.startswith("stable-baselines3") for r in requires))
        venv = self.make_venv("venv")
        self.run_ok([os.path.join(venv, "bin", "pip"), "install", wheel], env=self.env)
        self.play(venv)

    def test_install_from_the_source_tree(self):
        copy_sources(self.tmp)
        venv = self.make_venv("venv")
        self.run_ok([os.path.join(venv, "bin", "pip"), "install", "--no-build-isolation",
                     "./python"], env=dict(self.env, PROTOC=os.environ["PROTOC"]))
        self.play(venv)


if __name__ == "__main__":
    unittest.main()
