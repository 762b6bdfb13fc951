#include "berm_sim/assets/output_files.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include "berm_sim/assets/asset_error.h"

namespace berm_sim {

void writeFileAtomically(const std::string& file, const std::string& text) {
  static std::atomic<unsigned> counter{0};
  const std::string tmp = file + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw AssetError(file, "", "cannot create the temporary file '" + tmp + "'");
    f << text;
    f.flush();
    if (!f) {
      f.close();
      std::remove(tmp.c_str());
      throw AssetError(file, "", "cannot write the temporary file '" + tmp + "'");
    }
  }
  if (std::rename(tmp.c_str(), file.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw AssetError(file, "", "cannot rename '" + tmp + "' into place: " + why);
  }
}

std::string readTextFile(const std::string& file) {
  std::ifstream f(file, std::ios::binary);
  if (!f) throw AssetError(file, "", "cannot open the file");
  std::string t((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) throw AssetError(file, "", "cannot read the file");
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  return t;
}

void makeDirectories(const std::string& dir) {
  std::string cur;
  for (std::size_t i = 0; i <= dir.size(); ++i) {
    if ((i == dir.size() || dir[i] == '/') && !cur.empty()) ::mkdir(cur.c_str(), 0777);
    if (i < dir.size()) cur += dir[i];
  }
  struct stat st;
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw AssetError(dir, "", "cannot create the folder");
}

bool fileExists(const std::string& file) {
  struct stat st;
  return ::stat(file.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace berm_sim
