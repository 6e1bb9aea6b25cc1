"""Things Penumbra does not simulate, gathered so that each is one warning listing what it concerns."""

POINT_LIGHTS = "Point lights are not simulated (only area lights are)"
SPOT_LIGHTS = "Spot lights are not simulated (only area lights are)"
SUN_LIGHTS = "Sun lights are not simulated (only area lights are)"
LIGHT_SPREAD = "An area light's spread below 180 degrees is not simulated: it emits like a diffuse surface"
WORLD_LIGHT = "World lighting is not simulated: the sky is black to Penumbra"
TEXTURES = ("Image textures and other node inputs are not simulated: the socket's own colour is used "
            "in their place")
OTHER_SHADERS = "Shaders other than Principled, Diffuse and Emission are not simulated: they reflect nothing"
NON_DIFFUSE = "Metallic and transmissive parts are not simulated: only the diffuse part reflects"
TWO_SIDED_EMISSION = ("Emission leaves both sides of a face in Cycles but only the front in Penumbra; "
                      "mix it with Geometry > Backfacing to make Cycles match")
INSTANCES = "Instances (of collections, vertices, faces) are not exported: make them real to bake them"
NOT_MESHES = "Only meshes receive results: these take part in the lighting only"
SHARED_MESHES = ("These meshes are shared by several objects: their vertex colors go on new objects "
                 "holding the adaptive mesh")


class Notices:
    def __init__(self):
        self._names = {}

    def add(self, notice, name):
        names = self._names.setdefault(notice, [])
        if name not in names:
            names.append(name)

    def messages(self):
        return [f"{notice}: {', '.join(repr(name) for name in names)}"
                for notice, names in self._names.items()]
