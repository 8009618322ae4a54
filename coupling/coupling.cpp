// The coupling layer (Bullet rigid bodies, assimp meshes, Akinci two-way coupling) arrives with the
// rigid-coupling issue; until then the target exists so that the layer order is fixed:
// fluid <- coupling <- app.
namespace swirl::coupling {
int layerVersion() { return 0; }
}  // namespace swirl::coupling
