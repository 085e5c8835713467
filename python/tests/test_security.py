# Copyright 2026 The Lunar Lander Service Authors.
"""The client side of TLS and bearer tokens against real servers (certificates made by
scripts/make-test-pki.sh with the openssl CLI, tokens in an --auth-tokens file): the token
from the argument, a file or LANDER_TOKEN; the token's identity and quota; missing, wrong
and read-only tokens; a wrong CA; mutual TLS."""

import hashlib
import os
import secrets
import subprocess
import tempfile
import unittest
from unittest import mock

import grpc

import lander_client as lc
from lander_test_server import ServerProcess

SOURCE = os.environ.get("LANDER_PYTHON_SOURCE",
                        os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
PKI_SCRIPT = os.path.join(SOURCE, "..", "scripts", "make-test-pki.sh")
TMP = None
TOKEN = secrets.token_hex(32)
READ_ONLY = secrets.token_hex(32)
TLS_SERVER = MTLS_SERVER = None


def make_pki(folder):
    subprocess.run(["bash", PKI_SCRIPT, folder], check=True, stdout=subprocess.DEVNULL)
    return {name: os.path.join(folder, name) for name in
            ("ca.pem", "server.pem", "server.key", "client.pem", "client.key")}


def setUpModule():
    global TMP, PKI, OTHER_PKI, TLS_SERVER, MTLS_SERVER, TOKENS
    TMP = tempfile.TemporaryDirectory(prefix="lander-python-security-")
    PKI = make_pki(os.path.join(TMP.name, "pki"))
    OTHER_PKI = make_pki(os.path.join(TMP.name, "other"))
    TOKENS = os.path.join(TMP.name, "tokens")
    with open(TOKENS, "w") as f:
        f.write("# test tokens\n")
        f.write(hashlib.sha256(TOKEN.encode()).hexdigest() + " python-user max_envs=8\n")
        f.write(hashlib.sha256(READ_ONLY.encode()).hexdigest() + " watcher scope=read-only\n")
    tls = ["--tls-cert", PKI["server.pem"], "--tls-key", PKI["server.key"],
           "--auth-tokens", TOKENS]
    TLS_SERVER = ServerProcess(*tls)
    MTLS_SERVER = ServerProcess(*tls, "--tls-client-ca", PKI["ca.pem"])


def tearDownModule():
    TLS_SERVER.stop()
    MTLS_SERVER.stop()
    TMP.cleanup()


def tls_env(num_envs=2, server=None, **kwargs):
    kwargs.setdefault("tls_ca", PKI["ca.pem"])
    kwargs.setdefault("connect_timeout", 3.0)
    return lc.RemoteVectorEnv(num_envs, (server or TLS_SERVER).address, **kwargs)


class TokenTest(unittest.TestCase):

    def test_token_argument_over_tls(self):
        with tls_env(token=TOKEN) as envs:
            obs, _ = envs.reset(seed=0)
            envs.step([0, 1])
            self.assertEqual(obs.shape, (2, 8))
            # The token's max_envs=8 is this client's quota (2 held, 7 more refused).
            with self.assertRaises(lc.ResourceExhaustedError):
                tls_env(7, token=TOKEN)

    def test_token_from_file_and_environment(self):
        path = os.path.join(TMP.name, "token")
        with open(path, "w") as f:
            f.write(TOKEN + "\n")
        with tls_env(token_file=path) as envs:
            envs.reset(seed=0)
        with mock.patch.dict(os.environ, {"LANDER_TOKEN": TOKEN}):
            with tls_env() as envs:
                envs.reset(seed=0)
            with lc.RemoteEnv(TLS_SERVER.address, tls_ca=PKI["ca.pem"]) as env:
                env.reset(seed=0)

    def test_missing_or_wrong_token(self):
        with mock.patch.dict(os.environ, {}, clear=False):
            os.environ.pop("LANDER_TOKEN", None)
            for token in (None, secrets.token_hex(32)):
                with self.assertRaises(lc.UnauthenticatedError) as caught:
                    tls_env(token=token)
                self.assertEqual(caught.exception.code, grpc.StatusCode.UNAUTHENTICATED)
                self.assertIsInstance(caught.exception, PermissionError)

    def test_read_only_token_cannot_make(self):
        with self.assertRaises(lc.PermissionDeniedError) as caught:
            tls_env(token=READ_ONLY)
        self.assertEqual(caught.exception.code, grpc.StatusCode.PERMISSION_DENIED)

    def test_plaintext_to_tls_server_fails(self):
        with self.assertRaises(lc.UnavailableError):
            lc.RemoteVectorEnv(1, TLS_SERVER.address, token=TOKEN, connect_timeout=1.0)


class TlsTest(unittest.TestCase):

    def test_wrong_ca_is_refused(self):
        with self.assertRaises(lc.UnavailableError):
            tls_env(tls_ca=OTHER_PKI["ca.pem"], token=TOKEN, connect_timeout=1.0)

    def test_mutual_tls(self):
        with tls_env(server=MTLS_SERVER, tls_cert=PKI["client.pem"], tls_key=PKI["client.key"],
                     token=TOKEN) as envs:
            envs.reset(seed=0)
            envs.step([0, 0])
        with self.assertRaises(lc.UnavailableError):  # no client certificate
            tls_env(server=MTLS_SERVER, token=TOKEN, connect_timeout=1.0)
        with self.assertRaises(lc.UnavailableError):  # one the server's CA did not sign
            tls_env(server=MTLS_SERVER, tls_cert=OTHER_PKI["client.pem"],
                    tls_key=OTHER_PKI["client.key"], token=TOKEN, connect_timeout=1.0)


if __name__ == "__main__":
    unittest.main()
