"""Node-building helpers shared by the water, floor, sky and OSL code.

Sockets are looked up by identifier, never by display name: display names change between
Blender versions (5.0 renamed the Fresnel, Noise and Attribute outputs "Fac" to "Factor"; the
identifier is "Fac" in 4.2, 4.5 and 5.0) and repeat on one node (Mix: A_Float, A_Color, ...).
Node-group sockets are looked up through the group's interface, whose names are ours.
"""


def socket(sockets, identifier):
    """The socket of `sockets` (a node's inputs or outputs) with this identifier."""
    for s in sockets:
        if s.identifier == identifier:
            return s
    known = ", ".join(s.identifier for s in sockets)
    raise KeyError(f"no socket with identifier {identifier!r} (has {known})")


def inp(node, identifier):
    return socket(node.inputs, identifier)


def out(node, identifier):
    return socket(node.outputs, identifier)


def _interface_identifier(tree, name, in_out):
    for item in tree.interface.items_tree:
        if item.item_type == "SOCKET" and item.in_out == in_out and item.name == name:
            return item.identifier
    raise KeyError(f"node group {tree.name!r} has no {in_out.lower()} socket {name!r}")


def _group_tree(node):
    """The node group a group node instances, or the group a Group Input/Output node sits in."""
    return node.node_tree if node.bl_idname.endswith("NodeGroup") else node.id_data


def group_input(node, name):
    """The socket carrying the group's input `name`: an input of a group node, or an output of
    the Group Input node inside the group."""
    sockets = node.outputs if node.bl_idname == "NodeGroupInput" else node.inputs
    return socket(sockets, _interface_identifier(_group_tree(node), name, "INPUT"))


def group_output(node, name):
    """The socket carrying the group's output `name`: an output of a group node, or an input of
    the Group Output node inside the group."""
    sockets = node.inputs if node.bl_idname == "NodeGroupOutput" else node.outputs
    return socket(sockets, _interface_identifier(_group_tree(node), name, "OUTPUT"))


class NodeBuilder:
    """Create nodes and links in a node tree with less noise."""

    def __init__(self, tree):
        self.tree = tree
        self.nodes = tree.nodes
        self.links = tree.links

    def node(self, kind, x=0, y=0, **props):
        n = self.nodes.new(kind)
        n.location = (x, y)
        for key, value in props.items():
            setattr(n, key, value)
        return n

    def link(self, out_socket, in_socket):
        self.links.new(out_socket, in_socket)

    def math(self, op, a, b=None, x=0, y=0, clamp=False):
        """A Math node computing op(a, b); a and b are numbers or output sockets."""
        n = self.node("ShaderNodeMath", x, y, operation=op, use_clamp=clamp)
        for sock, v in zip(n.inputs, (a, b), strict=False):
            if v is None:
                continue
            if isinstance(v, int | float):
                sock.default_value = v
            else:
                self.link(v, sock)
        return n.outputs[0]

    def vmath(self, op, a, b=None, x=0, y=0, scale=None):
        """A Vector Math node computing op(a, b) (`scale`: REFRACT's ratio, SCALE's factor);
        a, b and scale are values or output sockets. Returns the "Value" output of the
        operations that give a number, else "Vector"."""
        n = self.node("ShaderNodeVectorMath", x, y, operation=op)
        for identifier, v in (("Vector", a), ("Vector_001", b), ("Scale", scale)):
            if v is None:
                continue
            sock = socket(n.inputs, identifier)
            if isinstance(v, int | float | tuple):
                sock.default_value = v
            else:
                self.link(v, sock)
        scalar = op in {"DOT_PRODUCT", "LENGTH", "DISTANCE"}
        return socket(n.outputs, "Value" if scalar else "Vector")


def link_once(tree, out_socket, in_socket):
    """Link out_socket -> in_socket unless that link exists."""
    if not any(link.from_socket == out_socket for link in in_socket.links):
        tree.links.new(out_socket, in_socket)


def linked_source(in_socket):
    """The output socket linked into `in_socket`, or None."""
    links = in_socket.links
    return links[0].from_socket if links else None
