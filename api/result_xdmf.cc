// result_xdmf.cc: the XDMF 3 text written beside a result file, so that ParaView opens its
// frames (grains, contact network, grid fields) as a time series.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "api/hdf5_io.h"
#include "api/result_writer_impl.h"

namespace api {

using namespace h5;

namespace {

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string fmt_double(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string base_name(const std::string& path) {
  std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

std::string ResultWriter::Impl::xdmf() const {
  const std::string h5 = xml_escape(base_name(final_path));
  std::vector<FrameMeta> sorted = frames;
  std::sort(sorted.begin(), sorted.end(),
            [](const FrameMeta& a, const FrameMeta& b) { return a.index < b.index; });
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
    << "  <Domain>\n"
    << "    <Grid Name=\"frames\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  auto item = [&](const std::string& indent, const std::string& dims, const char* type,
                  const std::string& path) {
    o << indent << "<DataItem Dimensions=\"" << dims << "\" " << type
      << " Format=\"HDF\">" << h5 << ":" << xml_escape(path) << "</DataItem>\n";
  };
  for (const FrameMeta& m : sorted) {
    const std::string fp = "/frames/" + frame_name(m.index);
    const std::string n = std::to_string(m.n), nc = std::to_string(m.nc);
    o << "      <Grid Name=\"frame_" << frame_name(m.index)
      << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "        <Time Value=\"" << fmt_double(m.time) << "\"/>\n"
      << "        <Information Name=\"u_over_h\" Value=\"" << fmt_double(m.u_over_h)
      << "\"/>\n";
    if (m.n > 0) {
      o << "        <Grid Name=\"grains\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\" NodesPerElement=\"1\">\n";
      item("            ", n, H5TypeOf<int32_t>::xdmf(), fp + "/grains/vertex");
      o << "          </Topology>\n"
        << "          <Geometry GeometryType=\"XYZ\">\n";
      item("            ", n + " 3", H5TypeOf<double>::xdmf(), fp + "/grains/position");
      o << "          </Geometry>\n";
      auto scalar = [&](const char* name, const char* type) {
        o << "          <Attribute Name=\"" << name
          << "\" AttributeType=\"Scalar\" Center=\"Node\">\n";
        item("            ", n, type, fp + "/grains/" + name);
        o << "          </Attribute>\n";
      };
      auto vector = [&](const char* name) {
        o << "          <Attribute Name=\"" << name
          << "\" AttributeType=\"Vector\" Center=\"Node\">\n";
        item("            ", n + " 3", H5TypeOf<double>::xdmf(), fp + "/grains/" + name);
        o << "          </Attribute>\n";
      };
      const char* dbl = H5TypeOf<double>::xdmf();
      scalar("omega_deg", dbl);
      scalar("r", dbl);
      scalar("vx", dbl);
      scalar("vy", dbl);
      scalar("dx", dbl);
      scalar("dy", dbl);
      scalar("id", H5TypeOf<uint32_t>::xdmf());
      scalar("chain_id", H5TypeOf<int32_t>::xdmf());
      vector("velocity");
      vector("displacement");
      o << "        </Grid>\n";
    }
    if (m.nc > 0) {
      o << "        <Grid Name=\"contacts\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << nc
        << "\" NodesPerElement=\"2\">\n";
      item("            ", nc + " 2", H5TypeOf<int32_t>::xdmf(), fp + "/contacts/ij");
      o << "          </Topology>\n"
        << "          <Geometry GeometryType=\"XYZ\">\n";
      item("            ", n + " 3", H5TypeOf<double>::xdmf(), fp + "/grains/position");
      o << "          </Geometry>\n";
      auto cell = [&](const char* name, const char* type) {
        o << "          <Attribute Name=\"" << name
          << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n";
        item("            ", nc, type, fp + "/contacts/" + name);
        o << "          </Attribute>\n";
      };
      cell("fn", H5TypeOf<double>::xdmf());
      cell("fx", H5TypeOf<double>::xdmf());
      cell("fy", H5TypeOf<double>::xdmf());
      cell("strong", H5TypeOf<uint8_t>::xdmf());
      o << "          <Attribute Name=\"force\" AttributeType=\"Vector\" Center=\"Cell\">\n";
      item("            ", nc + " 3", H5TypeOf<double>::xdmf(), fp + "/contacts/force");
      o << "          </Attribute>\n"
        << "        </Grid>\n";
    }
    for (const GridMeta& g : m.grids) {
      // XDMF lists dimensions, origin and spacing slowest axis first: (y, x).
      o << "        <Grid Name=\"" << xml_escape(g.name) << "\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"2DCoRectMesh\" Dimensions=\"" << g.ny << " "
        << g.nx << "\"/>\n"
        << "          <Geometry GeometryType=\"ORIGIN_DXDY\">\n"
        << "            <DataItem Name=\"Origin\" Dimensions=\"2\" NumberType=\"Float\" "
           "Precision=\"8\" Format=\"XML\">"
        << fmt_double(g.origin[1]) << " " << fmt_double(g.origin[0]) << "</DataItem>\n"
        << "            <DataItem Name=\"Spacing\" Dimensions=\"2\" NumberType=\"Float\" "
           "Precision=\"8\" Format=\"XML\">"
        << fmt_double(g.spacing[1]) << " " << fmt_double(g.spacing[0]) << "</DataItem>\n"
        << "          </Geometry>\n"
        << "          <Attribute Name=\"" << xml_escape(g.name)
        << "\" AttributeType=\"Scalar\" Center=\"Node\">\n";
      item("            ", std::to_string(g.ny) + " " + std::to_string(g.nx),
           H5TypeOf<double>::xdmf(), fp + "/grids/" + g.name);
      o << "          </Attribute>\n"
        << "        </Grid>\n";
    }
    o << "      </Grid>\n";
  }
  o << "    </Grid>\n"
    << "  </Domain>\n"
    << "</Xdmf>\n";
  return o.str();
}

}  // namespace api
