#pragma once
// A dense 2-D grid of cells in absolute cell coordinates (cell (ix, iy) covers
// [ix * res, (ix + 1) * res) x [iy * res, (iy + 1) * res) of the map frame)
// that grows by whole margins when asked to cover more, up to a cap on its
// side length so that memory stays bounded however far the points reach.

#include <algorithm>
#include <cstddef>
#include <vector>

namespace forager::estimation::slam {

template <typename Cell>
class GrowingGrid {
  public:
    GrowingGrid(double resolution_m, int max_cells_per_side, int growth_margin_cells)
        : resolution_m_(resolution_m > 0.0 ? resolution_m : 0.5),
          max_side_(std::max(1, max_cells_per_side)),
          margin_(std::max(0, growth_margin_cells)) {}

    double resolution_m() const { return resolution_m_; }
    int x0() const { return x0_; }  // cell coordinate of column 0
    int y0() const { return y0_; }  // cell coordinate of row 0
    int width() const { return width_; }
    int height() const { return height_; }
    bool empty() const { return width_ == 0; }

    bool Contains(int ix, int iy) const {
        return ix >= x0_ && iy >= y0_ && ix < x0_ + width_ && iy < y0_ + height_;
    }
    std::size_t Index(int ix, int iy) const {
        return static_cast<std::size_t>(iy - y0_) * width_ + (ix - x0_);
    }
    Cell* Find(int ix, int iy) { return Contains(ix, iy) ? &cells_[Index(ix, iy)] : nullptr; }
    const Cell* Find(int ix, int iy) const {
        return Contains(ix, iy) ? &cells_[Index(ix, iy)] : nullptr;
    }
    std::vector<Cell>& cells() { return cells_; }
    const std::vector<Cell>& cells() const { return cells_; }

    // Grows the grid (with the margin) to cover the inclusive box. False, and
    // the grid unchanged, when the result would exceed the side cap.
    bool Cover(int ix_min, int iy_min, int ix_max, int iy_max) {
        if (ix_min > ix_max || iy_min > iy_max) return true;
        if (!empty() && Contains(ix_min, iy_min) && Contains(ix_max, iy_max)) return true;
        // The smallest box holding the grid and the request.
        long long bx0 = ix_min, by0 = iy_min, bx1 = ix_max, by1 = iy_max;  // inclusive
        if (!empty()) {
            bx0 = std::min<long long>(bx0, x0_);
            by0 = std::min<long long>(by0, y0_);
            bx1 = std::max<long long>(bx1, x0_ + width_ - 1);
            by1 = std::max<long long>(by1, y0_ + height_ - 1);
        }
        const long long w0 = bx1 - bx0 + 1, h0 = by1 - by0 + 1;
        if (w0 > max_side_ || h0 > max_side_) return false;
        // Margins on each side, as much of them as the cap leaves room for.
        const long long mx = std::min<long long>(margin_, (max_side_ - w0) / 2);
        const long long my = std::min<long long>(margin_, (max_side_ - h0) / 2);
        Resize(static_cast<int>(bx0 - mx), static_cast<int>(by0 - my),
               static_cast<int>(w0 + 2 * mx), static_cast<int>(h0 + 2 * my));
        return true;
    }

    // Resets every cell, keeping the extent.
    void ClearCells() { std::fill(cells_.begin(), cells_.end(), Cell{}); }

    // Fresh cells over exactly another grid's extent, allocated in one step.
    template <typename OtherCell>
    void ResetToExtentOf(const GrowingGrid<OtherCell>& other) {
        cells_.assign(static_cast<std::size_t>(other.width()) * other.height(), Cell{});
        x0_ = other.x0();
        y0_ = other.y0();
        width_ = other.width();
        height_ = other.height();
    }

  private:
    void Resize(int nx0, int ny0, int w, int h) {
        std::vector<Cell> grown(static_cast<std::size_t>(w) * h);
        for (int r = 0; r < height_; ++r) {
            const int ty = y0_ + r - ny0;
            std::copy_n(cells_.begin() + static_cast<std::ptrdiff_t>(r) * width_, width_,
                        grown.begin() + static_cast<std::ptrdiff_t>(ty) * w + (x0_ - nx0));
        }
        cells_ = std::move(grown);
        x0_ = nx0;
        y0_ = ny0;
        width_ = w;
        height_ = h;
    }

    double resolution_m_;
    int max_side_;
    int margin_;
    int x0_ = 0, y0_ = 0, width_ = 0, height_ = 0;
    std::vector<Cell> cells_;
};

}  // namespace forager::estimation::slam
