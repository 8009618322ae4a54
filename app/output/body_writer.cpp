#include "app/output/body_writer.h"

#include "app/output/file_util.h"
#include "app/scene/scene_schema.h"

#include <cstdio>
#include <sstream>

namespace swirl {

namespace {

Json vec(const Vec3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

}  // namespace

void BodyWriter::writeFrame(RigidCoupling& rigid, int frame, double time) {
    if (csv_.empty())
        csv_ = "frame,time,name,type,com_x,com_y,com_z,origin_x,origin_y,origin_z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,"
               "fluid_fx,fluid_fy,fluid_fz,fluid_tx,fluid_ty,fluid_tz,motor_torque\n";
    std::ostringstream rows;
    rows.precision(9);
    Json frameJson = Json::object();
    frameJson["frame"] = frame;
    frameJson["time"] = time;
    Json list = Json::array();
    const auto& states = rigid.states();
    for (std::size_t k = 0; k < states.size(); ++k) {
        const BodyState& s = states[k];
        const Eigen::Quaterniond& q = s.orientation;
        rows << frame << ',' << time << ',' << s.name << ',' << bodyMotionName(s.motion);
        for (const Vec3d* v : {&s.centreOfMass, &s.origin}) rows << ',' << v->x() << ',' << v->y() << ',' << v->z();
        rows << ',' << q.w() << ',' << q.x() << ',' << q.y() << ',' << q.z();
        for (const Vec3d* v : {&s.linearVelocity, &s.angularVelocity, &s.meanFluidForce, &s.meanFluidTorque})
            rows << ',' << v->x() << ',' << v->y() << ',' << v->z();
        rows << ',' << s.meanMotorTorque << '\n';
        Json b = Json::object();
        b["name"] = s.name;
        b["translation"] = vec(s.origin);
        b["rotation_quaternion_wxyz"] = Json::array({q.w(), q.x(), q.y(), q.z()});
        b["centre_of_mass"] = vec(s.centreOfMass);
        list.push_back(b);
        if (meshes_) {
            const std::string path = dir_ + "/" + frameFileName(s.name, frame, "obj");
            const std::string tmp = path + ".tmp";
            writeObj(rigid.worldMesh(k), tmp, s.name + " at t = " + std::to_string(time) + " s");
            if (std::rename(tmp.c_str(), path.c_str()) != 0) {
                std::remove(tmp.c_str());
                throw std::runtime_error(path + ": cannot rename the written mesh into place");
            }
        }
    }
    frameJson["bodies"] = list;
    csv_ += rows.str();
    writeFileAtomically(dir_ + "/" + frameFileName("bodies", frame, "json"), frameJson.dump(2) + "\n");
    writeFileAtomically(dir_ + "/bodies.csv", csv_);
    rigid.restartAverages();
}

}  // namespace swirl
