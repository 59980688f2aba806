"""Reading PyBullet's printed output for the reason it refused a URDF."""

from handretarget.sim.pybullet_output import pybullet_cause

# What PyBullet 3.2.7 prints for a .glb visual, and for a joint whose parent link is not in the URDF
GLB = (
    "b3Warning[examples/Importers/ImportURDFDemo/UrdfFindMeshFile.h,54]:\n"
    "hand.urdf:18: invalid mesh filename extension '.glb'\n"
    "b3Error[examples/Importers/ImportURDFDemo/BulletUrdfImporter.cpp,121]:\n"
    "Could not parse visual element for Link:b3Error[examples/Importers/ImportURDFDemo/BulletUrdfImporter.cpp,121]:\n"
    "hand_base_linkb3Error[examples/Importers/ImportURDFDemo/BulletUrdfImporter.cpp,121]:\n"
    "failed to parse link"
)
PARENT = (
    "b3Error[examples/Importers/ImportURDFDemo/BulletUrdfImporter.cpp,121]:\n"
    "Cannot find parent link for a jointb3Error[examples/Importers/ImportURDFDemo/BulletUrdfImporter.cpp,121]:\n"
    "knuckle"
)


def test_the_lines_that_say_what_went_wrong():
    assert pybullet_cause(GLB) == (
        "hand.urdf:18: invalid mesh filename extension '.glb'; Could not parse visual element for Link: "
        "hand_base_link failed to parse link"
    )
    noise = "b3Warning[x.cpp,126]:\nNo inertial data for link, using mass=1\n"
    assert pybullet_cause(noise + PARENT) == "Cannot find parent link for a joint knuckle"


def test_the_last_lines_where_none_says():
    assert pybullet_cause("pybullet build time: Jan 29 2025\n" + "\n".join(f"line {i}" for i in range(9))) == (
        "line 5; line 6; line 7; line 8"
    )
    assert pybullet_cause("") == "it printed no reason"
