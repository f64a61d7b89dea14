"""The federation's HELICS set-up, the same at every federate: TCP cores, one global endpoint per
federate named after it, time in steps of 1 ns.

The federation moves in lock-step: every federate requests the next nanosecond of HELICS time, so
each grant is one step for all, and a message sent in one step is read in the next. HELICS time
thus counts the federation's steps (an exchange, a batch out and its answers back, takes two); the
simulated time of each call travels in the message. Federates that wait for a message at a later
time, to be woken by it, were seen to miss it (HELICS 3.6.1: no grant, the federation stuck).
"""
from __future__ import annotations

import socket
import time
from urllib.parse import urlsplit

NETWORK = "network"  # the network federate's name and endpoint
STEP = 1e-9  # s, HELICS's time resolution and each exchange's step
MESSAGE_LIMIT = 4000  # bytes: HELICS's default buffer is 4096 a message (a larger one, or a larger buffer,
# was seen to break its TCP cores' connection or time grants)
CONNECT = 10.0  # s a federate waits for the broker before it gives up
LOOPBACK = ("127.0.0.1", "localhost", "::1")
_helics = None


def lib():
    """The HELICS bindings, imported on first use (they are only needed by a distributed run)."""
    global _helics
    if _helics is None:
        import helics

        _helics = helics
    return _helics


def seconds(step: int) -> float:
    """A step as a HELICS time: a quarter ns above it, so that HELICS's conversion to whole ns lands
    on it whether it truncates or rounds."""
    return (step + 0.25) * STEP


def split(address: str) -> tuple[str, int]:
    """'tcp://HOST:PORT' or 'HOST:PORT' → (host, port); ValueError naming what was expected."""
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme != "tcp" or not parts.hostname or parts.port is None:
        raise ValueError(f"{address!r}: expected a broker's TCP address, tcp://HOST:PORT")
    return parts.hostname, parts.port


def reachable(address: str, timeout: float = 5.0) -> str | None:
    """None where something listens at the broker's address; else why not (within timeout s)."""
    host, port = split(address)
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return None
    except OSError as exc:
        return exc.strerror or str(exc)


def free_port() -> int:
    """A TCP port nothing listens on now (for a broker this run starts on this machine)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Federate:
    """One message federate with its endpoint, joined to its peers' (federate names): send(), wait()
    for what arrives, leave()."""

    def __init__(self, name: str, address: str, peers: list[str]):
        h = lib()
        host, port = split(address)
        # a broker elsewhere reaches this core on an outside interface (HELICS's default: loopback)
        outside = "" if host in LOOPBACK else " --ipv4"
        info = h.helicsCreateFederateInfo()
        h.helicsFederateInfoSetCoreTypeFromString(info, "tcp")
        h.helicsFederateInfoSetCoreInitString(
            info, f"--federates=1 --broker_address={host} --brokerport={port} --timeout={CONNECT:g}s "
                  f"--useosport{outside} --loglevel=no_print")  # ports of its own: runs side by side do not meet
        h.helicsFederateInfoSetTimeProperty(info, h.HELICS_PROPERTY_TIME_DELTA, STEP)
        try:
            self.fed = h.helicsCreateMessageFederate(name, info)
        except h.HelicsException as exc:
            raise ConnectionError(f"cannot join the HELICS broker at {address}: {exc}") from None
        finally:
            h.helicsFederateInfoFree(info)
        self.name, self.h = name, h
        self.endpoint = h.helicsFederateRegisterGlobalEndpoint(self.fed, name, "")
        for peer in peers:  # declared, so that HELICS orders each federate's time after its peers'
            h.helicsEndpointAddDestinationTarget(self.endpoint, peer)
            h.helicsEndpointAddSourceTarget(self.endpoint, peer)
        self.granted = 0  # the step, in ns of HELICS time

    def start(self, waiting=None, within: float | None = None) -> None:
        """Into executing mode: back once every federate the broker waits for has joined.
        waiting(): called while they join (a few times a second); within: s to give up after."""
        h = self.h
        if waiting is None:
            h.helicsFederateEnterExecutingMode(self.fed)
            return
        end = None if within is None else time.monotonic() + within
        h.helicsFederateEnterExecutingModeAsync(self.fed)
        while not h.helicsFederateIsAsyncOperationCompleted(self.fed):
            if end is not None and time.monotonic() > end:
                raise ConnectionError(f"not every federate joined the broker within {within:g} s")
            waiting()
            time.sleep(0.05)
        h.helicsFederateEnterExecutingModeComplete(self.fed)

    def send(self, to: str, data: bytes) -> None:
        """data to federate `to`, read there in the next step."""
        try:
            self.h.helicsEndpointSendBytesToAt(self.endpoint, data, to, seconds(self.granted + 1))
        except self.h.HelicsException as exc:
            raise ConnectionError(f"{self.name}: sending to {to} failed: {exc}") from None

    def wait(self) -> list[tuple[str, bytes]]:
        """The next step, and the messages it brought."""
        h = self.h
        try:
            self.granted = round(h.helicsFederateRequestTime(self.fed, seconds(self.granted + 1)) / STEP)
        except h.HelicsException as exc:  # the broker or a peer lost
            raise ConnectionError(f"{self.name}: the federation failed: {exc}") from None

        out = []
        while h.helicsEndpointHasMessage(self.endpoint):
            m = h.helicsEndpointGetMessage(self.endpoint)
            out.append((h.helicsMessageGetOriginalSource(m), bytes(h.helicsMessageGetBytes(m))))
            h.helicsMessageFree(m)
        return out

    def present(self, name: str) -> bool:
        """Whether federate name is still in the federation (a query to the broker)."""
        h = self.h
        query = h.helicsCreateQuery(name, "exists")
        try:
            return str(h.helicsQueryExecute(query, self.fed)).strip().lower() == "true"
        except h.HelicsException:
            return False
        finally:
            h.helicsQueryFree(query)

    def leave(self) -> None:
        h = self.h
        try:
            h.helicsFederateDisconnect(self.fed)
        finally:
            h.helicsFederateFree(self.fed)
