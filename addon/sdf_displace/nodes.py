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


_SKIPPED_PROPS = {"rna_type", "location", "width", "height", "dimensions", "select", "label", "show_options",
                  "show_preview", "hide", "show_texture", "color", "use_custom_color"}


def _value(v):
    try:
        return tuple(v)
    except TypeError:
        return v


def upstream_nodes(socket):
    """Names of the nodes whose outputs reach `socket` (through any number of links)."""
    names, todo = set(), [socket]
    while todo:
        for link in todo.pop().links:
            node = link.from_node
            if node.name not in names:
                names.add(node.name)
                todo.extend(node.inputs)
    return names


def tree_fingerprint_parts(tree, _seen=None, only=None):
    """Texts that change whenever what a node tree computes can change: every node's settings and
    input values, the links, image files (with their modification times) and node groups' trees.
    only: a set of node names to cover (those feeding one socket), None for the whole tree."""
    import os

    import bpy

    seen = set() if _seen is None else _seen
    parts = []
    if tree is None or tree.name_full in seen:
        return parts
    seen.add(tree.name_full)
    for node in sorted(tree.nodes, key=lambda n: n.name):
        if only is not None and node.name not in only:
            continue
        parts.append("%s|%s" % (node.bl_idname, node.name))
        for prop in node.bl_rna.properties:
            if prop.identifier in _SKIPPED_PROPS or prop.type == "COLLECTION":
                continue
            value = getattr(node, prop.identifier, None)
            if prop.type == "POINTER":
                if isinstance(value, bpy.types.NodeTree):
                    parts.append("group:%s" % value.name_full)
                    parts += tree_fingerprint_parts(value, seen)
                    continue
                value = getattr(value, "filepath", None) or getattr(value, "name", None)
                if isinstance(value, str) and os.path.isfile(bpy.path.abspath(value)):
                    value = "%s@%s" % (value, os.path.getmtime(bpy.path.abspath(value)))
            parts.append("%s=%r" % (prop.identifier, _value(value)))
        for sock in node.inputs:
            if hasattr(sock, "default_value"):
                parts.append("in:%s=%r" % (sock.identifier, _value(sock.default_value)))
    for link in tree.links:
        if only is not None and link.to_node.name not in only:
            continue
        parts.append("link:%s.%s>%s.%s%s" % (link.from_node.name, link.from_socket.identifier, link.to_node.name,
                                             link.to_socket.identifier, " muted" if link.is_muted else ""))
    return parts


def linked_socket(socket):
    """The output socket feeding `socket`, through reroutes (None if unlinked or muted)."""
    while socket is not None and socket.is_linked:
        link = socket.links[0]
        if not link.is_valid or link.is_muted:
            return None
        if link.from_node.type != "REROUTE":
            return link.from_socket
        socket = link.from_node.inputs[0]
    return None
