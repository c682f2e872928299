"""``tceas-ctrl lab``: the lab served on 127.0.0.1 by Panel's server, one LabApp per session."""

import socket
import sys

__all__ = ["serve", "free_port"]


def free_port(host="127.0.0.1"):
    """A TCP port free on `host` now (the system picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return sock.getsockname()[1]


def _check_port(host, port):
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # as Tornado binds
        try:
            sock.bind((host, port))
        except OSError as exc:
            raise OSError(f"port {port} on {host} cannot be served ({exc.strerror or exc}): "
                          "pick another port, or omit --port for a free one") from None


def serve(port=None, open_browser=True, controllers=(), settings=None, host="127.0.0.1",
          ready=None):
    """Serve the lab until Ctrl-C (or SIGTERM); one :class:`~tceas_ctrl.lab.page.LabApp` per session.

    Parameters
    ----------
    port : int, optional
        TCP port; a free one if omitted.
    open_browser : bool, optional
        Open the page in the default browser.
    controllers : sequence of str, optional
        Your controllers, ``"module:function"``, offered beside the paper's.
    settings : LabSettings, optional
        Where every session's widgets start.
    host : str, optional
        The address served: 127.0.0.1 (this machine only) by default.
    ready : callable, optional
        Called with the URL once the server listens (the CLI prints it).

    Returns
    -------
    None
        When the server is stopped.

    Raises
    ------
    OSError
        If the port cannot be served (in use, or not allowed), naming it.
    """
    port = free_port(host) if port is None else port
    _check_port(host, port)       # Tornado's own failure leaks its socket (a ResourceWarning)
    import panel as pn

    from .page import LabApp

    url = f"http://{host}:{port}/"

    def session():
        return LabApp(settings, controllers).layout

    server = pn.serve({"/": session}, port=port, address=host, show=False, start=False,
                      title="tceas-ctrl lab", threaded=False,
                      websocket_origin=[f"{host}:{port}", f"localhost:{port}"])
    server.start()
    if ready is not None:
        ready(url)
    if open_browser:
        import webbrowser
        server.io_loop.add_callback(lambda: webbrowser.open(url))
    try:
        server.io_loop.start()
    finally:
        server.stop()
        print("tceas-ctrl lab: stopped", file=sys.stderr)
