// Reads an ns-2 movement trace with ns-3's Ns2MobilityHelper and prints
// every node's position at t = 0, dt, 2 dt, ... as CSV
// (t_s,node,x_m,y_m,z_m): what scripts/export/check.py compares with
// skycell's own positions.
//
// Usage: ns2_positions TRACE NODES STEP_S STEPS
#include <cstdio>
#include <cstdlib>
#include <string>

#include "ns3/core-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"

using namespace ns3;

static void Print(NodeContainer nodes, double t) {
  for (uint32_t j = 0; j < nodes.GetN(); ++j) {
    Vector p = nodes.Get(j)->GetObject<MobilityModel>()->GetPosition();
    std::printf("%.6f,%u,%.6f,%.6f,%.6f\n", t, j, p.x, p.y, p.z);
  }
}

int main(int argc, char **argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s TRACE NODES STEP_S STEPS\n", argv[0]);
    return 2;
  }
  std::string trace = argv[1];
  uint32_t n = std::atoi(argv[2]);
  double step = std::atof(argv[3]);
  int steps = std::atoi(argv[4]);
  NodeContainer nodes;
  nodes.Create(n);
  Ns2MobilityHelper helper(trace);
  helper.Install(nodes.Begin(), nodes.End());
  std::printf("t_s,node,x_m,y_m,z_m\n");
  for (int k = 0; k <= steps; ++k) {
    Simulator::Schedule(Seconds(k * step), &Print, nodes, k * step);
  }
  Simulator::Stop(Seconds(steps * step + 1.0));
  Simulator::Run();
  Simulator::Destroy();
  return 0;
}
