"""Reading Blender shader node trees: the active output, and what feeds a socket."""


def active_output(tree, node_type):
    """The output node of `node_type` Cycles would use (the active one, else the first), or None."""
    outs = [n for n in tree.nodes if n.type == node_type and getattr(n, "target", "ALL") in ("ALL", "CYCLES")]
    active = [n for n in outs if n.is_active_output]
    return (active or outs or [None])[0]


def linked_node(socket):
    """The node feeding `socket`, through reroutes (None if unlinked or muted)."""
    while socket is not None and socket.is_linked:
        link = socket.links[0]
        if not link.is_valid or link.is_muted:
            return None
        node = link.from_node
        if node.type != "REROUTE":
            return node
        socket = node.inputs[0]
    return None


def color(socket):
    """The RGB of a colour socket's own value."""
    return tuple(float(c) for c in socket.default_value[:3])
