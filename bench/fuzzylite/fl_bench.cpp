// Times fuzzylite 6.0 on a MATLAB .fis file: N evaluations on seeded uniform random inputs inside
// the input ranges (a table of 4096 input rows, cycled), one thread.
//
//   g++ -O2 -std=c++11 fl_bench.cpp -o fl_bench -lfuzzylite
//   ./fl_bench FILE.fis [N] [RESOLUTION]
//
// RESOLUTION sets the integral defuzzifiers' number of samples (default 101, to match
// MATLAB's and absbench's 101 output points). Prints evals/s and a checksum.
#include <fl/Headers.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s FILE.fis [N] [RESOLUTION]\n", argv[0]);
        return 2;
    }
    const long n = argc > 2 ? std::atol(argv[2]) : 1000000;
    const int resolution = argc > 3 ? std::atoi(argv[3]) : 101;
    fl::Engine* engine = nullptr;
    try {
        engine = fl::FisImporter().fromFile(argv[1]);
    } catch (fl::Exception& e) {
        std::fprintf(stderr, "fuzzylite: cannot import %s: %s\n", argv[1], e.what());
        return 2;
    }
    for (std::size_t i = 0; i < engine->numberOfOutputVariables(); ++i) {
        fl::OutputVariable* out = engine->getOutputVariable(i);
        if (fl::IntegralDefuzzifier* d = dynamic_cast<fl::IntegralDefuzzifier*>(out->getDefuzzifier())) {
            d->setResolution(resolution);
        }
    }
    const std::size_t n_in = engine->numberOfInputVariables();
    std::mt19937_64 rng(42);
    std::vector<double> xs;
    for (int r = 0; r < 4096; ++r) {
        for (std::size_t i = 0; i < n_in; ++i) {
            fl::InputVariable* v = engine->getInputVariable(i);
            std::uniform_real_distribution<double> u(v->getMinimum(), v->getMaximum());
            xs.push_back(u(rng));
        }
    }
    fl::OutputVariable* y = engine->getOutputVariable(0);
    double checksum = 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < n; ++k) {
        const double* x = &xs[(k & 4095) * n_in];
        for (std::size_t i = 0; i < n_in; ++i) engine->getInputVariable(i)->setValue(x[i]);
        engine->process();
        checksum += y->getValue();
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("fuzzylite 6.0: %ld evals in %.3f s = %.0f evals/s (resolution %d, checksum %.6e)\n", n,
                s, n / s, resolution, checksum);
    delete engine;
    return 0;
}
