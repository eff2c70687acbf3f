// Prints the reference's tip position (mm) for the cases on stdin: 6 tensions (N), tip force (N), tip moment (N m).
#include "cosseratrodmodel.h"  // tdcr-modeling/c++/include
#include <iostream>
#include <chrono>
#include <cstdio>
int main()
{
    double t[6], f[3], l[3];
    while (std::cin >> t[0] >> t[1] >> t[2] >> t[3] >> t[4] >> t[5] >> f[0] >> f[1] >> f[2] >> l[0] >> l[1] >> l[2]) {
        CosseratRodModel model;
        Eigen::MatrixXd q(6,1);
        for (int i = 0; i < 6; i++) q(i,0) = t[i];
        Eigen::MatrixXd frames;
        auto start = std::chrono::steady_clock::now();
        bool ok = model.forwardKinematics(frames, q, Eigen::Vector3d(f[0], f[1], f[2]), Eigen::Vector3d(l[0], l[1], l[2]));
        double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        int last = frames.cols() / 4 - 1;
        Eigen::Vector3d p = frames.block(0, 4*last + 3, 3, 1) * 1000.0;
        std::printf("%d %.9f %.9f %.9f %.3e %.2f\n", ok ? 1 : 0, p(0), p(1), p(2), model.getFinalResudial(), ms);
    }
}
