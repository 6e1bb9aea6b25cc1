"""Blender materials as Penumbra's Kd (diffuse reflectance) and Ke (emitted exitance)."""

from ..core import notices
from ..core.scene_export import Material, clamped_reflectance

DEFAULT_SURFACE = (0.8, 0.8, 0.8)  # what Cycles shows for faces without a material
BLACK = (0.0, 0.0, 0.0)


def socket_colour(node, names, material_name, found):
    """The first input among NAMES as RGB; a linked input counts by its own value, with a notice."""
    socket = next((node.inputs[name] for name in names if name in node.inputs), None)
    if socket is None:
        return BLACK
    if socket.is_linked:
        source = socket.links[0].from_node
        if source.type == "RGB":
            return tuple(source.outputs[0].default_value[:3])
        found.add(notices.TEXTURES, material_name)
    value = socket.default_value
    return tuple(value[:3]) if hasattr(value, "__len__") else (float(value),) * 3


def socket_value(node, name, material_name, found):
    socket = node.inputs.get(name)
    if socket is None:
        return 0.0
    if socket.is_linked:
        found.add(notices.TEXTURES, material_name)
    return float(socket.default_value)


def scaled(colour, factor):
    return tuple(factor * c for c in colour)


def added(a, b):
    return tuple(x + y for x, y in zip(a, b))


def is_backfacing(socket):
    link = socket.links[0] if socket.is_linked else None
    return (link is not None and link.from_node.type == "NEW_GEOMETRY"
            and link.from_socket.name == "Backfacing")


class ShaderReading:
    """Walks the shader tree from the material output, summing Kd and Ke by their weights."""

    def __init__(self, material_name, found):
        self.name, self.found = material_name, found
        self.kd, self.ke = BLACK, BLACK

    def visit(self, socket, weight, front_only=False):
        if weight == 0 or not socket.is_linked:
            return
        node = socket.links[0].from_node
        if node.type == "BSDF_PRINCIPLED":
            metallic = socket_value(node, "Metallic", self.name, self.found)
            transmission = socket_value(node, "Transmission", self.name, self.found) + socket_value(
                node, "Transmission Weight", self.name, self.found)
            if metallic > 0 or transmission > 0:
                self.found.add(notices.NON_DIFFUSE, self.name)
            diffuse = max(0.0, 1 - metallic) * max(0.0, 1 - transmission)
            self.kd = added(self.kd, scaled(socket_colour(node, ("Base Color",), self.name, self.found),
                                            weight * diffuse))
            strength = socket_value(node, "Emission Strength", self.name, self.found)
            self.emit(scaled(socket_colour(node, ("Emission Color", "Emission"), self.name, self.found),
                             weight * strength), front_only)
        elif node.type == "BSDF_DIFFUSE":
            self.kd = added(self.kd, scaled(socket_colour(node, ("Color",), self.name, self.found), weight))
        elif node.type == "EMISSION":
            strength = socket_value(node, "Strength", self.name, self.found)
            self.emit(scaled(socket_colour(node, ("Color",), self.name, self.found), weight * strength),
                      front_only)
        elif node.type == "ADD_SHADER":
            self.visit(node.inputs[0], weight, front_only)
            self.visit(node.inputs[1], weight, front_only)
        elif node.type == "MIX_SHADER":
            factor = node.inputs["Fac"]
            if is_backfacing(factor):  # factor 0 on the front: the first shader is the front's
                self.visit(node.inputs[1], weight, True)
            else:
                mix = 0.5 if factor.is_linked else float(factor.default_value)
                if factor.is_linked:
                    self.found.add(notices.TEXTURES, self.name)
                self.visit(node.inputs[1], weight * (1 - mix), front_only)
                self.visit(node.inputs[2], weight * mix, front_only)
        else:
            self.found.add(notices.OTHER_SHADERS, self.name)

    def emit(self, exitance, front_only):
        if max(exitance) <= 0:
            return
        self.ke = added(self.ke, exitance)
        if not front_only:
            self.found.add(notices.TWO_SIDED_EMISSION, self.name)


def active_output(tree):
    outputs = [node for node in tree.nodes if node.type == "OUTPUT_MATERIAL"]
    for target in ("CYCLES", "ALL", "EEVEE"):
        for node in outputs:
            if node.is_active_output and node.target == target:
                return node
    return outputs[0] if outputs else None


def penumbra_material(material, found, warnings):
    """The Penumbra Material of a Blender material (None: faces without a material)."""
    if material is None:
        return Material("no material", DEFAULT_SURFACE, BLACK)
    if not material.use_nodes or material.node_tree is None:
        return Material(material.name, clamped_reflectance(material.diffuse_color, material.name, warnings),
                        BLACK)
    reading = ShaderReading(material.name, found)
    output = active_output(material.node_tree)
    if output is not None:
        reading.visit(output.inputs["Surface"], 1.0)
    return Material(material.name, clamped_reflectance(reading.kd, material.name, warnings), reading.ke)
