# Copyright 2026 The Lunar Lander Service Authors.
"""The install path a newcomer takes works offline: `pip install --no-build-isolation
./python` into a venv made with --system-site-packages (Debian's python3-venv, python3-pip,
python3-setuptools; grpcio, protobuf and numpy from Debian), then the package imports from
the venv and talks to a server."""

import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest

from lander_test_server import ServerProcess

SOURCE = os.environ.get("LANDER_PYTHON_SOURCE",
                        os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


class PipInstallTest(unittest.TestCase):

    def test_install_into_venv_and_use(self):
        with tempfile.TemporaryDirectory() as tmp:
            # A copy of the two folders the build reads, so the build writes nothing into the
            # source tree (pip builds in place).
            shutil.copytree(SOURCE, os.path.join(tmp, "python"),
                            ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__",
                                                          "lander_pb2.py"))
            shutil.copytree(os.path.join(SOURCE, "..", "proto"), os.path.join(tmp, "proto"))
            venv = os.path.join(tmp, "venv")
            subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", venv],
                           check=True)
            env = dict(os.environ, PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
            env.pop("PYTHONPATH", None)  # only the venv's own site-packages
            subprocess.run([os.path.join(venv, "bin", "pip"), "install", "--no-build-isolation",
                            "./python"], cwd=tmp, env=env, check=True, capture_output=True)
            server = ServerProcess()
            try:
                script = textwrap.dedent(f"""
                    import lander_client, lander_client.lander_pb2
                    assert lander_client.__file__.startswith({venv!r}), lander_client.__file__
                    with lander_client.RemoteVectorEnv(2, {server.address!r}) as envs:
                        obs, _ = envs.reset(seed=0)
                        print("ok", obs.shape)
                """)
                out = subprocess.run([os.path.join(venv, "bin", "python"), "-c", script],
                                     cwd=tmp, env=env, check=True, capture_output=True,
                                     text=True).stdout
            finally:
                server.stop()
            self.assertIn("ok (2, 8)", out)


if __name__ == "__main__":
    unittest.main()
