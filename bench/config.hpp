// The benchmark's description of one model, written by bench/run.py (one `key value...` line
// each) and read by the harness: what the Pinocchio baseline needs to compute the same law as
// codegen/derive/control.py, and where the inputs are.
#ifndef BENCH_CONFIG_HPP
#define BENCH_CONFIG_HPP

#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace bench {

struct Config {
    std::map<std::string, std::vector<std::string>> entries;

    static Config read(const std::string &path)
    {
        std::ifstream in(path);
        if (!in) throw std::runtime_error("cannot open " + path);
        Config c;
        std::string line;
        while (std::getline(in, line)) {
            if (line.empty() || line[0] == '#') continue;
            std::istringstream s(line);
            std::string key, tok;
            s >> key;
            std::vector<std::string> values;
            while (s >> tok) values.push_back(tok);
            c.entries[key] = values;
        }
        return c;
    }
    const std::vector<std::string> &list(const std::string &key) const
    {
        auto it = entries.find(key);
        if (it == entries.end()) throw std::runtime_error("config: missing key " + key);
        return it->second;
    }
    bool has(const std::string &key) const { return entries.count(key) != 0; }
    std::string str(const std::string &key) const
    {
        const auto &l = list(key);
        if (l.size() != 1) throw std::runtime_error("config: " + key + " expects one value");
        return l[0];
    }
    std::vector<double> nums(const std::string &key) const
    {
        std::vector<double> out;
        for (const auto &t : list(key)) out.push_back(std::stod(t));
        return out;
    }
    std::vector<int> ints(const std::string &key) const
    {
        std::vector<int> out;
        for (const auto &t : list(key)) out.push_back(std::stoi(t));
        return out;
    }
    int integer(const std::string &key) const { return std::stoi(str(key)); }
    double num(const std::string &key) const { return std::stod(str(key)); }
};

} // namespace bench

#endif
