# Copyright 2026 The Lunar Lander Service Authors.
"""How to reach lander-server: the address, the client's identity, TLS and the bearer token,
as the C++ clients take them (client/channel.h, lander-client's flags).

Every call carries `x-lander-client-id` (the server keys vector ownership and quotas on it)
and, when a token is known, `authorization: Bearer <token>`. The token comes from the
`token` argument, else from the file `token_file`, else from the LANDER_TOKEN environment
variable.
"""

import dataclasses
import os
import socket
from typing import Optional, Sequence, Tuple

import grpc

from lander_client import errors

DEFAULT_ADDRESS = "127.0.0.1:50051"
CLIENT_ID_KEY = "x-lander-client-id"
TOKEN_ENV = "LANDER_TOKEN"


def default_client_id() -> str:
    """"<hostname>-<pid>", as the C++ client's DefaultClientId."""
    return f"{socket.gethostname()}-{os.getpid()}"


@dataclasses.dataclass
class ConnectionOptions:
    """Where and how to connect.

    address: a gRPC target: "host:port", "dns:///name:port" (with round_robin, spread over
        every address the name resolves to), "unix:///abs/path" or "unix:rel/path".
    client_id: sent as x-lander-client-id; None gives "<hostname>-<pid>".
    token / token_file: the bearer token (default: $LANDER_TOKEN).
    tls_ca: PEM file of the CA that signed the server's certificate; setting it (or
        tls_cert) makes the channel TLS. tls_cert + tls_key: the client's certificate and key,
        for servers that require mutual TLS. tls_server_name: the name to check the server's
        certificate against, when it differs from the address's host.
    round_robin: spread calls over every resolved address (gRPC's round_robin policy); a
        session is one call, so each session stays on the replica it started on.
    connect_timeout: seconds to wait for the connection when an env is made.
    channel_options: extra gRPC channel arguments, (key, value) pairs.
    """

    address: str = DEFAULT_ADDRESS
    client_id: Optional[str] = None
    token: Optional[str] = None
    token_file: Optional[str] = None
    tls_ca: Optional[str] = None
    tls_cert: Optional[str] = None
    tls_key: Optional[str] = None
    tls_server_name: Optional[str] = None
    round_robin: bool = False
    connect_timeout: float = 10.0
    channel_options: Sequence[Tuple[str, object]] = ()

    def resolved_token(self) -> Optional[str]:
        if self.token:
            return self.token
        if self.token_file:
            with open(self.token_file, encoding="utf-8") as f:
                token = f.read().strip()
            if not token:
                raise ValueError(f"token file {self.token_file} is empty")
            return token
        return os.environ.get(TOKEN_ENV) or None

    def metadata(self) -> Tuple[Tuple[str, str], ...]:
        """The metadata every call sends."""
        pairs = [(CLIENT_ID_KEY, self.client_id or default_client_id())]
        token = self.resolved_token()
        if token:
            pairs.append(("authorization", f"Bearer {token}"))
        return tuple(pairs)

    def uses_tls(self) -> bool:
        return bool(self.tls_ca or self.tls_cert or self.tls_key)

    def credentials(self) -> grpc.ChannelCredentials:
        if bool(self.tls_cert) != bool(self.tls_key):
            raise ValueError("tls_cert and tls_key go together: give both (mutual TLS) or neither")

        def read(path):
            with open(path, "rb") as f:
                return f.read()

        return grpc.ssl_channel_credentials(
            root_certificates=read(self.tls_ca) if self.tls_ca else None,
            private_key=read(self.tls_key) if self.tls_key else None,
            certificate_chain=read(self.tls_cert) if self.tls_cert else None)


def make_channel(options: ConnectionOptions, connection_index: int = 0) -> grpc.Channel:
    """A channel to `options.address`. Channels with different connection_index values never
    share a TCP connection (so several sessions can use several server I/O threads)."""
    args = [("grpc.use_local_subchannel_pool", 1),
            ("lander.connection_index", connection_index)]
    if options.round_robin:
        args.append(("grpc.lb_policy_name", "round_robin"))
    if options.tls_server_name:
        args.append(("grpc.ssl_target_name_override", options.tls_server_name))
    args.extend(options.channel_options)
    if options.uses_tls():
        return grpc.secure_channel(options.address, options.credentials(), options=args)
    return grpc.insecure_channel(options.address, options=args)


def wait_ready(channel: grpc.Channel, options: ConnectionOptions) -> None:
    """Blocks until `channel` is connected; UnavailableError after options.connect_timeout."""
    try:
        grpc.channel_ready_future(channel).result(timeout=options.connect_timeout)
    except grpc.FutureTimeoutError:
        raise errors.UnavailableError(
            f"could not connect to lander-server at {options.address} within "
            f"{options.connect_timeout:g} s: is it running (lander-server --listen ...), and "
            f"do address, TLS settings and firewall match?") from None
