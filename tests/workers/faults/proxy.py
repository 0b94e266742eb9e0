"""A TCP proxy on loopback between a worker and PostgreSQL, which a test partitions and heals at will.

A partition here is a black hole: every connection stays open, nothing is closed or reset, and the
bytes of both directions are held (read and kept, in order) until `heal()` forwards them, as a
network that stops delivering and later recovers. A peer that closes meanwhile has its close
held too, and passed on after the bytes. A connection opened during a partition reaches the
server only after the heal.

What the proxy cannot show: its kernel acknowledges every byte a worker sends and answers every
keepalive probe, so TCP keepalives and `tcp_user_timeout` never fire across it, on either end.

The proxy reads the protocol's message framing (v3: a startup message, then a type byte and a
length per message) to partition at a precise point:
- `partition_after(pattern)`: just after the server received a statement whose SQL matches
  (a simple Query, or an extended-protocol Bind of a statement whose Parse matched, up to its
  Sync): the server runs it and waits inside the transaction for a COMMIT that never comes.
  With `followed_by`, only where the same connection's next statement matches that too (which
  transaction it is), and that next statement is held: the server has the first, not the second;
- `partition_between_transactions()`: when a client starts a request while none of the proxy's
  connections has a transaction open or a request in flight; that request is held, so the
  server sees nothing of it.
It runs an asyncio loop in a daemon thread of its own; its methods may be called from any thread.
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import struct
import threading
import time

__all__ = ["PgProxy"]

_STARTUP_V3 = 196608
_SSL_REQUEST = 80877103
_GSSENC_REQUEST = 80877104
_CALL_TIMEOUT = 30.0  # [s] a call into the proxy's loop that takes longer is a bug of the proxy
_READ_SIZE = 65536
_UP, _DOWN = "client to server", "server to client"


class _Framer:
    """Splits one direction's bytes into protocol messages; `opaque` once it can no longer
    (an encrypted connection): then every chunk passes as it came."""

    def __init__(self, *, untyped_first: bool):
        self.buffer = bytearray()
        self.untyped = untyped_first  # the client's first messages carry no type byte
        self.single_bytes = 0  # the server's one-byte answers to SSL or GSS requests still due
        self.opaque = False

    def feed(self, data: bytes) -> list[bytes]:
        if self.opaque:
            return [data]
        self.buffer += data
        messages = []
        while self.buffer:
            if self.single_bytes:
                messages.append(bytes(self.buffer[:1]))
                del self.buffer[:1]
                self.single_bytes -= 1
                continue
            header = 4 if self.untyped else 5
            if len(self.buffer) < header:
                break
            length = struct.unpack("!I", self.buffer[header - 4 : header])[0] + header - 4
            if len(self.buffer) < length:
                break
            messages.append(bytes(self.buffer[:length]))
            del self.buffer[:length]
            if self.untyped and struct.unpack("!I", messages[-1][4:8])[0] == _STARTUP_V3:
                self.untyped = False
        return messages


class _Connection:
    """One client's connection through the proxy, with what the proxy knows of its session."""

    def __init__(self, client_reader, client_writer):
        self.client_reader, self.client_writer = client_reader, client_writer
        self.server_reader = self.server_writer = None
        self.up, self.down = _Framer(untyped_first=True), _Framer(untyped_first=False)
        self.held: list[tuple[str, bytes | None]] = []  # (direction, message), None: that side closed
        self.started = False  # the client's startup message went through: typed messages follow
        self.status = b""  # the transaction status of the server's last ReadyForQuery: I, T or E
        self.requests = 0  # Syncs and Queries sent that the server has not answered with ReadyForQuery
        self.unsynced = False  # extended-protocol messages sent since the last Sync
        self.statements: dict[bytes, str] = {}  # prepared statement name -> its SQL
        self.matched = False  # a Bind of a matching statement was sent: partition after its Sync
        self.awaiting_next = False  # the matching statement went through: partition if the next one follows it
        self.closed = False

    @property
    def quiet(self) -> bool:
        """Connected, no transaction open, no request in flight."""
        return self.status == b"I" and self.requests == 0 and not self.unsynced

    def server_port(self) -> int | None:
        if self.server_writer is None:
            return None
        return self.server_writer.get_extra_info("sockname")[1]


def _cstring(data: bytes, start: int) -> tuple[bytes, int]:
    end = data.index(b"\0", start)
    return data[start:end], end + 1


class PgProxy:
    """Forwards 127.0.0.1:`port` to the PostgreSQL server at `target_host`:`target_port` (see the
    module docstring). A context manager: `close()` ends every connection and the loop."""

    def __init__(self, target_port: int, *, target_host: str = "127.0.0.1"):
        self.target_host, self.target_port = target_host, target_port
        self.partitioned = threading.Event()
        self.partitioned_at: float | None = None  # [s] time.monotonic() when the partition began
        self._holding = False
        self._trigger: str | None = None  # "between", or "after" with `_pattern`
        self._pattern: re.Pattern | None = None
        self._followed_by: re.Pattern | None = None
        self._connections: list[_Connection] = []
        self._tasks: set[asyncio.Task] = set()
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="pg-proxy", daemon=True)
        self._thread.start()
        self._server = self._call(asyncio.start_server(self._accept, "127.0.0.1", 0))
        self.port = self._server.sockets[0].getsockname()[1]

    def __enter__(self) -> PgProxy:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def url(self, database: str, user: str = "postgres") -> str:
        """An SQLAlchemy URL of `database` through the proxy."""
        return f"postgresql+psycopg://{user}@127.0.0.1:{self.port}/{database}"

    # ------------------------------------------------------------------ control, from any thread
    def partition(self) -> None:
        """Stop forwarding now, in both directions, on every connection."""
        self._run(self._partition)

    def partition_after(self, pattern: str, *, followed_by: str | None = None) -> None:
        """Arm: partition just after the server received a statement whose SQL matches `pattern`
        (a regular expression, searched); with `followed_by`, only where the connection's next
        statement matches it, which is then held (see the module docstring)."""
        after = None if followed_by is None else re.compile(followed_by)
        self._run(lambda: self._arm("after", re.compile(pattern), after))

    def partition_between_transactions(self) -> None:
        """Arm: partition when a request starts while no connection has a transaction open."""
        self._run(lambda: self._arm("between", None, None))

    def heal(self) -> None:
        """Forward everything held, in order, pass on the closes held, and forward again."""
        self._call(self._heal())

    def server_ports(self) -> set[int]:
        """The local ports of the proxy's connections to the server (`pg_stat_activity.client_port`)."""
        return self._run(lambda: {port for c in self._connections if (port := c.server_port()) is not None})

    def close(self) -> None:
        """Close every connection (the peers see them end) and stop the proxy's loop."""
        if not self._loop.is_running():
            return
        self._call(self._close())
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=_CALL_TIMEOUT)
        self._loop.close()

    def _call(self, coroutine):
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop).result(timeout=_CALL_TIMEOUT)

    def _run(self, function):
        async def run():
            return function()

        return self._call(run())

    # ------------------------------------------------------------------ the loop's side
    def _arm(self, trigger: str, pattern: re.Pattern | None, followed_by: re.Pattern | None) -> None:
        self._trigger, self._pattern, self._followed_by = trigger, pattern, followed_by
        for connection in self._connections:
            connection.matched = connection.awaiting_next = False

    def _partition(self) -> None:
        if not self._holding:
            self._holding, self._trigger = True, None
            self.partitioned_at = time.monotonic()
            self.partitioned.set()

    async def _accept(self, reader, writer) -> None:
        connection = _Connection(reader, writer)
        self._connections.append(connection)
        if not self._holding:
            await self._connect_upstream(connection)
        self._spawn(self._pump(connection, _UP))

    async def _connect_upstream(self, connection: _Connection) -> None:
        try:
            connection.server_reader, connection.server_writer = await asyncio.open_connection(
                self.target_host, self.target_port
            )
        except OSError:
            self._close_connection(connection)
            return
        self._spawn(self._pump(connection, _DOWN))

    def _spawn(self, coroutine) -> None:
        task = self._loop.create_task(coroutine)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    async def _pump(self, connection: _Connection, direction: str) -> None:
        reader = connection.client_reader if direction == _UP else connection.server_reader
        framer = connection.up if direction == _UP else connection.down
        while not connection.closed:
            try:
                data = await reader.read(_READ_SIZE)
            except (ConnectionError, OSError):
                data = b""
            if not data:
                self._deliver(connection, direction, None)
                return
            for message in framer.feed(data):
                self._deliver(connection, direction, message)

    def _deliver(self, connection: _Connection, direction: str, message: bytes | None) -> None:
        """Forward one message (None: the sender closed) or hold it; partition where armed."""
        if connection.closed:
            return
        if self._holding or connection.server_writer is None:
            connection.held.append((direction, message))
            return
        if message is None:
            self._close_connection(connection)
            return
        if direction == _DOWN:
            self._from_server(connection, message)
            return
        if self._cut_before(connection, message):
            connection.held.append((direction, message))  # the request the partition cuts off
            self._partition()
            return
        connection.server_writer.write(message)
        self._from_client(connection, message)

    def _cut_before(self, connection: _Connection, message: bytes) -> bool:
        """Whether the partition begins before the client's `message` reaches the server."""
        if self._trigger == "between":
            return connection.started and self._all_quiet()
        if self._trigger != "after" or not connection.awaiting_next:
            return False
        connection.awaiting_next = False
        sql = self._statement_sql(connection, message)
        return sql is not None and self._followed_by.search(sql) is not None

    def _statement_sql(self, connection: _Connection, message: bytes) -> str | None:
        """The SQL a Query, Parse or Bind message runs (None for any other message)."""
        kind = message[:1]
        if kind == b"Q":
            return message[5:-1].decode(errors="replace")
        if kind == b"P":
            return _cstring(message, _cstring(message, 5)[1])[0].decode(errors="replace")
        if kind == b"B":
            return connection.statements.get(_cstring(message, _cstring(message, 5)[1])[0], "")
        return None

    def _all_quiet(self) -> bool:
        return all(c.quiet for c in self._connections if not c.closed)

    def _from_server(self, connection: _Connection, message: bytes) -> None:
        connection.client_writer.write(message)
        framer = connection.down
        if framer.opaque or len(message) == 1:  # the answer to an SSL or GSS request
            if message in (b"S", b"G"):  # encryption follows: the framing is unreadable from here
                connection.up.opaque = framer.opaque = True
            return
        if message[:1] == b"Z":
            connection.status, connection.requests = message[5:6], max(0, connection.requests - 1)

    def _from_client(self, connection: _Connection, message: bytes) -> None:
        framer = connection.up
        if framer.opaque:
            return
        if not connection.started:  # untyped: a length, then a code
            code = struct.unpack("!I", message[4:8])[0]
            if code == _STARTUP_V3:
                connection.started = True
            elif code in (_SSL_REQUEST, _GSSENC_REQUEST):
                connection.down.single_bytes += 1
            else:  # a cancel request: nothing of a session follows
                framer.opaque = connection.down.opaque = True
            return
        kind = message[:1]
        if kind == b"Q":
            connection.requests += 1
            if self._matches(self._statement_sql(connection, message)):
                self._matched(connection)
        elif kind == b"P":
            connection.unsynced = True
            connection.statements[_cstring(message, 5)[0]] = self._statement_sql(connection, message)
        elif kind == b"B":
            connection.unsynced = True
            connection.matched = connection.matched or self._matches(self._statement_sql(connection, message))
        elif kind == b"S":
            connection.requests, connection.unsynced = connection.requests + 1, False
            if connection.matched:
                connection.matched = False
                self._matched(connection)
        elif kind in (b"D", b"E", b"H", b"C"):
            connection.unsynced = True

    def _matched(self, connection: _Connection) -> None:
        """The server has a statement matching the armed pattern: partition now, or at the next one."""
        if self._followed_by is None:
            self._partition()
        else:
            connection.awaiting_next = True

    def _matches(self, sql: str) -> bool:
        return self._trigger == "after" and self._pattern is not None and self._pattern.search(sql) is not None

    async def _heal(self) -> None:
        self._holding = False
        # the connected first, with no await in between: a connection's new bytes must not pass its held ones
        opened_meanwhile = [c for c in self._connections if c.server_writer is None and not c.closed]
        for connection in self._connections:
            if connection.server_writer is not None:
                self._flush(connection)
        for connection in opened_meanwhile:
            await self._connect_upstream(connection)  # its bytes are held until it is connected
            self._flush(connection)
        self.partitioned.clear()

    def _flush(self, connection: _Connection) -> None:
        held, connection.held = connection.held, []
        for direction, message in held:
            self._deliver(connection, direction, message)

    def _close_connection(self, connection: _Connection) -> None:
        connection.closed = True
        for writer in (connection.client_writer, connection.server_writer):
            if writer is not None:
                with contextlib.suppress(Exception):  # already reset by its peer: closed either way
                    writer.close()

    async def _close(self) -> None:
        self._server.close()
        for connection in self._connections:
            self._close_connection(connection)
        for task in list(self._tasks):
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        with contextlib.suppress(Exception):
            await asyncio.wait_for(self._server.wait_closed(), timeout=1.0)
